"""Expansion of measured mode shapes onto an FE model, and test-FE correlation.

Takes any :class:`hcdamp.data.femodel.FEModel` (M, K over the free DOFs + DOF table) -- the
built-in plate, MatrixMarket, ANSYS -- never builds one (no import of dem or ema).

Public API (SI units; loaded on first use, :mod:`hcdamp.data._lazy`):

``map_sensors(dofs, sensors, outline=None) -> SensorMap``  (expansion.sensors)
    Sensor rows C (phi_sensor = C phi) through bilinear (tensor grid) or Delaunay-linear
    shape functions of the DOF table's UZ nodes; ``read_sensor_table(text)`` reads
    ``name,x,y[,direction]`` or ``name,node[,direction]``.
``expand(model, smap, modes, method="auto", noise=0.02, fe=None, serep_basis=None) -> Dataset``
    (expansion.expand)  EMS / SEREP / static / auto with per-mode ``method_used``,
    ``reason``, ``noise_gain``, ``gap``, ``serep_condition``, ``warning``, and the spatial-aliasing
    diagnostics ``paired_fe_frequency``, ``alias_mac``, ``alias_partner_frequency``, ``paired_mac``.
``sensor_auto_mac``, ``identify``, ``basis_aliasing``, ``shape_check``  (expansion.aliasing)
``fe_modes(model, fmax_hz=None, count=None)``  (expansion.femodes)
``pinned_modes(model, elim, fmax_hz)``, ``noise_gain(T, M, m_total)``  (expansion.diagnostics)
``mac``, ``pair_modes``, ``comac``, ``orthogonality``, ``correlate``  (expansion.correlate)
``effective_independence(Phi_c, n_sensors)``, ``check_layout(Phi_s, rms)``  (expansion.placement)
Lower level: ``eliminate(K, M, C)`` (expansion.constraint), ``ems``/``transfer``
(expansion.ems), ``serep``/``auto_basis``/``mdre`` (expansion.serep), ``static``.
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "correlate": ["comac", "correlate", "mac", "orthogonality", "pair_modes"],
    "diagnostics": ["noise_gain", "pinned_modes"],
    "expand": ["METHODS", "expand"],
    "femodes": ["fe_modes"],
    "measured": ["measured_modes", "real_shapes"],
    "placement": ["check_layout", "effective_independence"],
    "sensors": ["SensorMap", "map_sensors", "read_sensor_table"],
})
