"""Damping particles in honeycomb cells: DEM engine (kernels), ensembles, harmonic response.

Public API (SI units; loaded on first use, :mod:`hcdamp.data._lazy`):

- :class:`CellEnsemble` (engine): many independent cells of spheres stepped together;
  :func:`default_contact`, :func:`check_time_step`, :func:`time_step_limit`;
- :func:`cell_response` (response): one cell's harmonic response at a frequency and
  acceleration (dissipated power, describing function); :func:`settled_ensemble`;
- :mod:`hcdamp.dem.particles.kernels`: the njit step functions of the coupled transient.
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "engine": ["CellEnsemble", "check_time_step", "default_contact", "time_step_limit"],
    "response": ["cell_response", "settled_ensemble"],
})
