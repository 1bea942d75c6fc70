"""Reference data, loaders, errors and data contracts: the bottom layer of hcdamp.

What a script needs, by its home module (loaded on first use, see :mod:`hcdamp.data._lazy`):

- :mod:`hcdamp.data.reference`: the paper's tables and the default sensor layout
  (:func:`load_plate`, :func:`load_materials`, :func:`load_contact_pair`, :func:`load_bare_modes`,
  :func:`load_ansys_modes`, :func:`load_damping_table`, :func:`load_sensors`,
  :func:`read_sensors_csv`, :func:`to_sensors_csv`; :class:`PlateProperties`,
  :class:`ParticleMaterial`, :class:`ContactPair`);
- :mod:`hcdamp.data.errors`: :class:`InputError` (bad input: one line naming the source and the cause);
- :mod:`hcdamp.data.datasets`: the data contracts, a constructor and a validator per kind
  (:func:`make_recording`, :func:`check_recording`, :func:`make_frf`, :func:`check_frf`,
  :func:`make_modes`, :func:`check_modes`, :func:`make_simulation`, :func:`check_simulation`);
- :mod:`hcdamp.data.correlation`: :func:`mac`, :func:`automac`, :func:`comac`;
- :mod:`hcdamp.data.femodel`: :class:`FEModel` (M, K over the free DOFs and the DOF table);
- :mod:`hcdamp.data.constants`: :data:`G` (standard gravity, m/s^2).

All values in SI units unless a name says otherwise.
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "reference": ["ContactPair", "ParticleMaterial", "PlateProperties", "load_ansys_modes", "load_bare_modes",
                  "load_contact_pair", "load_damping_table", "load_materials", "load_plate", "load_sensors",
                  "read_sensors_csv", "to_sensors_csv"],
    "errors": ["InputError"],
    "datasets": ["check_frf", "check_modes", "check_recording", "check_simulation", "make_frf", "make_modes",
                 "make_recording", "make_simulation"],
    "correlation": ["automac", "comac", "mac"],
    "femodel": ["FEModel"],
    "constants": ["G"],
})
