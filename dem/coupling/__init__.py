"""The coupled simulator: a scene (plate, particle patches, excitation, sensors) run at L0, L1 or L2.

Public API (SI units; loaded on first use, :mod:`hcdamp.data._lazy`):

- scenes (scene): :func:`load_scene` (TOML file or the paper's default), :func:`scene_from_dict`,
  :func:`validate_scene`; :class:`Scene`, :class:`Patch`, :class:`Excitation`;
- the plan (plan): :func:`plan` (``fidelity="auto"`` picks the cheapest valid level, with
  reasons), :class:`Plan`, :func:`choose_fidelity`;
- running (simulate): :func:`simulate` (one result contract at every level), :func:`run_plan`;
  the levels themselves: :func:`simulate_l0` (lumped), :func:`solve_scene` (harmonic),
  :func:`simulate_l2` (transient);
- describing-function maps (maps): :func:`load_map`, :func:`find_map`, :func:`describing_function`;
- the excitation (excitation): :func:`base_acceleration`, :func:`band`, :func:`band_lines`,
  :func:`dwell_table`.
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "excitation": ["band", "band_lines", "base_acceleration", "dwell_table"],
    "harmonic": ["solve_scene"],
    "lumped": ["simulate_l0"],
    "maps": ["describing_function", "find_map", "load_map"],
    "plan": ["Plan", "choose_fidelity", "plan"],
    "scene": ["Excitation", "Patch", "Scene", "load_scene", "scene_from_dict", "validate_scene"],
    "simulate": ["run_plan", "simulate"],
    "transient": ["simulate_l2"],
})
