"""Damping particles in honeycomb cells: DEM engine (kernels), ensembles, harmonic response.

Public API: :class:`hcdamp.dem.particles.engine.CellEnsemble`, :func:`hcdamp.dem.particles.response.cell_response`,
:mod:`hcdamp.dem.particles.kernels` (njit step functions for the coupled transient).
"""
