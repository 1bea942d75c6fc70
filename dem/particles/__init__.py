"""Damping particles in honeycomb cells: DEM engine (kernels), ensembles, harmonic response.

Public API: :class:`dem.particles.engine.CellEnsemble`, :func:`dem.particles.response.cell_response`,
:mod:`dem.particles.kernels` (njit step functions for the coupled transient).
"""
