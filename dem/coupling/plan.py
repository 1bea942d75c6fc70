"""The explicit plan of a simulation: every ``auto`` choice of a scene resolved, with its reason.

:func:`plan` takes a pure :class:`~hcdamp.dem.coupling.scene.Scene` and decides, once and
visibly, what the simulators would otherwise decide inside themselves:

* the **fidelity** (``fidelity="auto"``): the cheapest level whose measured validity limits
  hold for the scene (:func:`choose_fidelity`):

  - **L0** (particles as rigidly attached mass) while the beds stay below lift-off at
    resonance: the peak cell acceleration of the loaded plate over the band,
    ``Gamma = max |a_cell| / g``, below :data:`L0_LIFT_OFF_MARGIN` (lift-off is at 1; a
    bed at rest moves with its walls and dissipates nothing).  A bare plate is always L0
    (exact).
  - **L1** (harmonic balance with describing-function maps) where its assumptions hold:
    a harmonic excitation (sweep or stepped sine), a map for every patch, the rigid-mass
    cell accelerations inside the map's range (:data:`MAP_FREQUENCY_SLACK`), wall tilt
    across a cell at most :data:`TILT_LIMIT` of the patch deflection, and - where a flying
    bed's second harmonic ``2 f`` falls on a lightly damped mode the patch drives (the case
    where single-harmonic L1 over-damped (3,1) by 12-23 % against L2) - the two-harmonic
    maps (then ``harmonics = 2``, within 10 % of L2 on the four excited modes).
  - **L2** (coupled DEM-plate transient) otherwise.

  The limits are the ones measured in ``docs/notes/2026-12-14-l1-vs-l2-mode-31.md`` (tilt on the
  paper's patch shown not to matter) and ``docs/notes/2026-12-15-second-harmonic-l1.md`` (the
  second harmonic); ``docs/notes/2026-12-20-simulator-interface.md`` lists them with what
  ``auto`` chooses on the paper's scene.  The cell accelerations are those of the particles held
  rigid, an upper bound (the beds' damping only lowers them), so the checks err towards the more
  expensive level, never the cheaper.
* the **representative cells** ``n_rep`` of each patch (L2 only;
  :func:`hcdamp.dem.coupling.transient.resolve_n_rep`);
* the **retained modes** (every plate mode up to ``scene.max_mode_hz``; solved once here and
  carried by the plan, so the simulators reuse them instead of re-solving).

A :class:`Plan` is frozen and printable (:meth:`Plan.describe`, :meth:`Plan.to_dict`); it holds
the solved plate and modes (not part of its equality or its text) so nothing is solved twice.
"""

from dataclasses import dataclass, field
import math
import warnings

import numpy as np

from hcdamp.data.constants import G
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.excitation import band_lines
from hcdamp.dem.coupling.modal import modal_plate, point_rows

#: Fidelities :func:`plan` accepts (``"auto"``: :func:`choose_fidelity`).
FIDELITIES = ("auto", "L0", "L1", "L2")
#: L0 holds while the peak cell acceleration stays below this many g (lift-off at 1 g, 20 % margin).
L0_LIFT_OFF_MARGIN = 0.8
#: Peak-to-RMS factor of a Gaussian random base acceleration (the 3-sigma peak).
RANDOM_PEAK_FACTOR = 3.0
#: Largest wall tilt across one cell, relative to the patch's largest deflection, of a retained
#: excited mode for L1: the paper's centre scene (0.0309 by this measure, 28x26 mesh), where L1 with two harmonics
#: agrees with L2 within 10 % on the four excited modes; larger tilts are not validated.
TILT_LIMIT = 0.032
#: A mode is "lightly damped" for the second-harmonic check below this damping ratio (with (3,3)
#: damped to 0.2 the single harmonic agreed with L2 within 2 %).
SECOND_HARMONIC_DAMPING = 0.1
#: Half-width of the band around ``2 f`` where a mode takes up a flying bed's second harmonic.
SECOND_HARMONIC_BAND = 0.1
#: A mode is driven by the patch when the patch's mean deflection of it is at least this share of the
#: largest among the modes the check considers.
SECOND_HARMONIC_DRIVE = 0.1
#: The map's frequency range may be exceeded by this fraction (held at its edge), as harmonic.py warns.
MAP_FREQUENCY_SLACK = 0.2
#: Representative points per patch side of the checks (the L1 default).
CHECK_POINTS_PER_SIDE = 4
#: Frequency step of the checks' sweep over the band, Hz.
CHECK_RESOLUTION_HZ = 0.5


@dataclass(frozen=True)
class Plan:
    """A scene's resolved simulation choices and why each was made.

    Attributes
    ----------
    scene : dem.coupling.scene.Scene
    requested : str
        The fidelity asked for (``"auto"`` or a level).
    fidelity : {"L0", "L1", "L2"}
        The level that runs.
    reason : str
        Why that level (one sentence with the numbers).
    harmonics : int
        L1: 1 or 2 (the cells' second harmonic); 1 at L0 and L2.
    n_rep : tuple of int or None
        L2: representative cells per patch; None at L0 and L1 (no DEM cells).
    n_rep_reason : str
    n_modes : int or None
        Retained plate modes (every mode up to ``max_mode_hz``); None at L0 (its loaded plate's
        eigenproblem retains its own).
    max_mode_hz : float
    checks : dict
        The quantities the fidelity choice measured (empty for a requested level):
        ``peak_cell_accel_g``, ``peak_frequency_hz``, ``tilt``, ``second_harmonic`` (the
        modes at ``2 f`` of a flying bed, or "none"), ``maps``.
    plate, modes :
        The scene's modal plate and retained modes (:func:`hcdamp.dem.coupling.modal.modal_plate`),
        reused by the simulators; not part of the plan's text or equality.
    """

    scene: object = field(repr=False)
    requested: str
    fidelity: str
    reason: str
    harmonics: int
    n_rep: tuple
    n_rep_reason: str
    n_modes: int
    max_mode_hz: float
    checks: dict = field(default_factory=dict, compare=False)
    plate: object = field(default=None, repr=False, compare=False)
    modes: object = field(default=None, repr=False, compare=False)

    @property
    def plate_and_modes(self):
        return self.plate, self.modes

    def to_dict(self):
        """The plan as JSON-ready data (the ``plan`` key of ``hcdamp simulate --json``)."""
        return {
            "requested": self.requested,
            "fidelity": self.fidelity,
            "reason": self.reason,
            "harmonics": int(self.harmonics),
            "n_rep": None if self.n_rep is None else [int(n) for n in self.n_rep],
            "n_rep_reason": self.n_rep_reason,
            "n_modes": None if self.n_modes is None else int(self.n_modes),
            "max_mode_hz": float(self.max_mode_hz),
            "checks": {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in self.checks.items()},
        }

    def describe(self):
        """The plan as a few lines of text."""
        lines = [f"fidelity {self.fidelity} ({'auto' if self.requested == 'auto' else 'requested'}): {self.reason}"]
        if self.fidelity == "L1":
            lines.append(f"harmonics {self.harmonics}")
        if self.n_rep is not None:
            lines.append(f"n_rep {list(self.n_rep)}: {self.n_rep_reason}")
        lines.append(f"{self.n_modes if self.n_modes is not None else 'all'} retained modes up to {self.max_mode_hz:g} Hz")
        return "\n".join(lines)


def plan(scene, fidelity="auto", harmonics=None, plate_and_modes=None):
    """Resolve the `scene`'s ``auto`` choices into a :class:`Plan`.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    fidelity : {"auto", "L0", "L1", "L2"}
        ``"auto"``: :func:`choose_fidelity`.
    harmonics : {None, 1, 2}
        L1's harmonics; None: 2 where :func:`choose_fidelity` finds the second harmonic matters
        (``auto``), else 1.  Only for L1 (or ``auto``).
    plate_and_modes : tuple, optional
        ``(plate, modes)`` of :func:`hcdamp.dem.coupling.modal.modal_plate` for `scene` (solved
        here otherwise, once, and only where a choice or the level needs them: not for L0).

    Returns
    -------
    Plan

    Raises
    ------
    InputError
        An unknown fidelity, harmonics other than 1 or 2, or harmonics with L0/L2.
    """
    if fidelity not in FIDELITIES:
        raise InputError(f"fidelity must be one of {', '.join(FIDELITIES)}, got {fidelity!r}")
    if harmonics not in (None, 1, 2):
        raise InputError(f"L1 harmonics must be 1 or 2, got {harmonics!r}")
    if harmonics not in (None, 1) and fidelity in ("L0", "L2"):
        raise InputError("harmonics applies to fidelity L1 only")
    solved = _Modal(scene, plate_and_modes)
    checks = {}
    if fidelity == "auto":
        level, reason, auto_harmonics, checks = choose_fidelity(scene, solved, harmonics)
        harmonics = auto_harmonics
    else:
        level, reason = fidelity, "requested"
    harmonics = 1 if harmonics is None or level != "L1" else int(harmonics)
    if level == "L2":
        from hcdamp.dem.coupling.transient import resolve_n_rep

        plate, modes = solved.get()
        n_rep = resolve_n_rep(scene, plate, modes)
        auto = [i for i, p in enumerate(scene.patches) if p.n_rep == "auto"]
        n_rep_reason = ("as given" if not auto else
                        f"patch(es) {auto} 'auto': the smallest symmetric count sampling the excited modes within "
                        f"target_accuracy = {scene.target_accuracy:g} of the patch's cells")
    else:
        n_rep, n_rep_reason = None, f"no DEM cells at {level}"
    if level != "L0":
        solved.get()
    plate, modes = solved.plate, solved.modes
    return Plan(scene=scene, requested=fidelity, fidelity=level, reason=reason, harmonics=harmonics, n_rep=n_rep,
                n_rep_reason=n_rep_reason, n_modes=None if modes is None else int(modes.sizes["mode"]),
                max_mode_hz=float(scene.max_mode_hz), checks=checks, plate=plate, modes=modes)


class _Modal:
    """The scene's modal plate, solved on first use (once per :func:`plan` call, never cached beyond it)."""

    def __init__(self, scene, plate_and_modes=None):
        self.scene = scene
        self.plate, self.modes = plate_and_modes if plate_and_modes is not None else (None, None)

    def get(self):
        if self.modes is None:
            self.plate, self.modes = modal_plate(self.scene)
        return self.plate, self.modes

    def bare_plate(self):
        if self.plate is None:
            from hcdamp.dem.plate import build_plate

            self.plate = build_plate(self.scene.plate_properties(), mesh=self.scene.mesh)
        return self.plate


def cell_acceleration(scene, plate, points):
    """Peak cell acceleration (g) at `points` over the excitation band, particles rigidly attached (L0).

    Returns
    -------
    frequency : numpy.ndarray
        Hz.
    accel_g : numpy.ndarray
        ``(frequency, point)`` amplitude, g (random excitation: the 3-sigma peak).
    """
    from hcdamp.dem.coupling.lumped import loaded_modes, transmissibility

    _, l0 = loaded_modes(scene, plate)
    f = band_lines(scene.excitation, CHECK_RESOLUTION_HZ)
    rows = point_rows(plate, l0, points["x"].values, points["y"].values)[:, 0, :]
    amp = scene.excitation.amplitude_g * (RANDOM_PEAK_FACTOR if scene.excitation.kind == "random" else 1.0)
    return f, np.abs(transmissibility(l0, rows, f)) * amp


def wall_tilt(scene, plate, modes):
    """Largest wall tilt across one cell relative to the patch's largest deflection, over the excited modes.

    For each patch and each excited mode (:func:`hcdamp.dem.coupling.transient.excited_mode_rows`):
    ``pitch max |grad phi| / max |phi|`` over the patch's cells, ``pitch = sqrt(area / cells)``.
    """
    from hcdamp.dem.coupling.transient import excited_mode_rows, patch_cells

    _, excited = excited_mode_rows(scene, plate, modes)
    worst = 0.0
    for p in scene.patches:
        if p.particles_per_cell == 0:
            continue
        x, y = patch_cells(p)
        r = point_rows(plate, excited, x, y)  # (cells, 3, modes)
        pitch = math.sqrt(p.size[0] * p.size[1] / p.cells)
        slope = np.hypot(r[:, 1, :], r[:, 2, :]).max(axis=0)
        defl = np.abs(r[:, 0, :]).max(axis=0)
        ok = defl > 0
        if ok.any():
            worst = max(worst, float(np.max(pitch * slope[ok] / defl[ok])))
    return worst


def second_harmonic_modes(scene, modes, phi_points, frequency, accel_g):
    """Retained modes that take up a flying bed's second harmonic.

    Where the cells can fly (``accel_g >= 1``), a lightly damped mode
    (:data:`SECOND_HARMONIC_DAMPING`) within :data:`SECOND_HARMONIC_BAND` of ``2 f`` that the
    patches drive (mean deflection over the points at least :data:`SECOND_HARMONIC_DRIVE` of
    the largest such mean) is driven by the bed's second harmonic.

    Returns
    -------
    list of str
        Their labels (empty: the single harmonic suffices).
    """
    flying = frequency[(accel_g >= 1.0).any(axis=1)]
    if flying.size == 0:
        return []
    f_modes = modes["frequency"].values
    zeta = modes["damping_ratio"].values
    drive = np.abs(phi_points.mean(axis=0))
    near = np.zeros(f_modes.size, bool)
    for k, fk in enumerate(f_modes):
        near[k] = np.any(np.abs(2.0 * flying / fk - 1.0) <= SECOND_HARMONIC_BAND)
    reach = f_modes <= 2.0 * (1.0 + SECOND_HARMONIC_BAND) * flying.max()
    if not reach.any() or drive[reach].max() == 0:
        return []
    hit = near & (zeta < SECOND_HARMONIC_DAMPING) & (drive >= SECOND_HARMONIC_DRIVE * drive[reach].max())
    return [str(modes["label"].values[k]) for k in np.flatnonzero(hit)]


def _maps_available(scene, patches, harmonics):
    """None if every patch has a map of that kind (shipped or cached), else the reason; and the maps."""
    from hcdamp.dem.coupling.maps import load_map

    maps = []
    for p in patches:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                maps.append(load_map(p.fill, p.material, scene.contact, kind="one" if harmonics == 1 else "two"))
        except InputError as error:
            return str(error), None
    return None, maps


def choose_fidelity(scene, solved, harmonics=None):
    """The cheapest fidelity whose measured validity limits hold for `scene` (module docstring).

    `solved` provides the scene's modal plate (``get()``) and its bare plate (``bare_plate()``);
    the modes are solved only if L0 does not hold.

    Returns
    -------
    fidelity : str
    reason : str
    harmonics : int or None
        L1's harmonics (None at L0/L2).
    checks : dict
        The measured quantities (:attr:`Plan.checks`).
    """
    from hcdamp.dem.coupling.harmonic import patch_points

    patches = [p for p in scene.patches if p.particles_per_cell > 0]
    if not patches:
        return "L0", "bare plate: L0 is exact (no particles)", None, {"peak_cell_accel_g": 0.0}
    points = patch_points(patches, CHECK_POINTS_PER_SIDE)
    f, accel = cell_acceleration(scene, solved.bare_plate(), points)
    i, j = np.unravel_index(int(np.argmax(accel)), accel.shape)
    peak, f_peak = float(accel[i, j]), float(f[i])
    checks = {"peak_cell_accel_g": peak, "peak_frequency_hz": f_peak}
    where = f"peak cell acceleration {peak:.3g} g at {f_peak:.1f} Hz (particles rigid)"
    if peak < L0_LIFT_OFF_MARGIN:
        return "L0", f"{where} < {L0_LIFT_OFF_MARGIN:g} g: the beds stay below lift-off", None, checks
    if scene.excitation.kind == "random":
        return "L2", f"{where} >= {L0_LIFT_OFF_MARGIN:g} g and random excitation: L1 needs a harmonic one", None, checks
    problem, maps = _maps_available(scene, patches, 1)
    if problem:
        checks["maps"] = problem
        return "L2", f"{where} >= {L0_LIFT_OFF_MARGIN:g} g and L1 has no map: {problem}", None, checks
    from hcdamp.dem.coupling.maps import describing_function

    for m in maps:
        fn = describing_function(m)
        top_g, top_hz = fn.accel_range_g[1], fn.frequency_range_hz[1]
        if peak > top_g:
            checks["maps"] = f"cells reach {peak:.3g} g, beyond the map's {top_g:g} g"
            return "L2", f"{where}: beyond the L1 map's range ({top_g:g} g)", None, checks
        if f.max() > top_hz * (1 + MAP_FREQUENCY_SLACK):
            checks["maps"] = f"band reaches {f.max():g} Hz, beyond the map's {top_hz:g} Hz"
            return "L2", f"band up to {f.max():g} Hz beyond the L1 map's {top_hz:g} Hz", None, checks
    checks["maps"] = "single-harmonic maps in range"
    plate, modes = solved.get()
    tilt = wall_tilt(scene, plate, modes)
    checks["tilt"] = tilt
    if tilt > TILT_LIMIT:
        return "L2", (f"{where}; wall tilt across a cell {tilt:.3g} > {TILT_LIMIT:g} of the deflection "
                      "(L1 neglects tilt)"), None, checks
    phi_p = point_rows(plate, modes, points["x"].values, points["y"].values)[:, 0, :]
    taken = second_harmonic_modes(scene, modes, phi_p, f, accel)
    checks["second_harmonic"] = ", ".join(taken) if taken else "none"
    if not taken:
        if harmonics == 2:
            return "L1", f"{where}; L1's limits hold (two harmonics requested)", 2, checks
        return "L1", (f"{where} >= {L0_LIFT_OFF_MARGIN:g} g; L1's limits hold (maps in range, tilt {tilt:.3g}, "
                      "no lightly damped mode at 2f of a flying bed)"), 1, checks
    why2 = f"a flying bed's second harmonic falls on lightly damped mode(s) {', '.join(taken)} the patch drives"
    if harmonics == 1:
        return "L2", f"{where}; {why2} and one harmonic was requested", None, checks
    problem, _ = _maps_available(scene, patches, 2)
    if problem:
        checks["maps"] = problem
        return "L2", f"{where}; {why2} and there is no two-harmonic map: {problem}", None, checks
    return "L1", f"{where}; {why2}: L1 with two harmonics (within 10% of L2 there)", 2, checks


__all__ = ["Plan", "plan", "choose_fidelity", "cell_acceleration", "wall_tilt", "second_harmonic_modes",
           "FIDELITIES", "L0_LIFT_OFF_MARGIN", "TILT_LIMIT", "SECOND_HARMONIC_DAMPING", "SECOND_HARMONIC_BAND"]
