"""The describing-function map contract: one- and two-harmonic maps of a bed of particles in a cell.

A map is measured on the cell engine (:mod:`hcdamp.dem.coupling.surrogate`,
:mod:`hcdamp.dem.coupling.second_harmonic`), stored as HDF5 (``data/maps/*.h5``, the user cache)
and read by L1.  Two kinds, told apart by the ``schema`` attr, both at :data:`SCHEMA_VERSION`:

``"describing_function"`` (one harmonic, kind ``"one"``)
    ``mass_ratio``, ``damping_ratio`` (mu, kappa; 1) and their ``*_ci`` over ``(accel, frequency)``
    (and the CI bound dimension), every value finite; ``accel`` (g) and ``frequency`` (Hz)
    coordinates positive and ascending, at least two values each.
``"describing_function_2h"`` (two harmonics, kind ``"two"``)
    ``mass_ratio``, ``damping_ratio``, ``nu_real``, ``nu_imag`` over
    ``(accel, frequency, ratio, phase)``, every value finite.

:func:`check_dfmap` validates either (or the `kind` asked for); :func:`make_dfmap` stamps the
schema of a kind on a built map and checks it.
"""

import numpy as np

from hcdamp.data.errors import InputError

SCHEMA_VERSION = 1
#: Map kind -> schema name.
SCHEMAS = {"one": "describing_function", "two": "describing_function_2h"}
KINDS = tuple(SCHEMAS)


def _check_one(ds, source):
    for name in ("mass_ratio", "damping_ratio", "mass_ratio_ci", "damping_ratio_ci"):
        if name not in ds:
            raise InputError(f"{source}: map lacks the variable {name}")
        if not np.all(np.isfinite(ds[name].values)):
            raise InputError(f"{source}: map variable {name} holds non-finite values")
    for dim in ("accel", "frequency"):
        if dim not in ds.coords:
            raise InputError(f"{source}: map lacks the coordinate {dim}")
        v = ds[dim].values
        if v.size < 2 or np.any(v <= 0) or np.any(np.diff(v) <= 0):
            raise InputError(f"{source}: map coordinate {dim} must be positive and ascending")


def _check_two(ds, source):
    for name in ("mass_ratio", "damping_ratio", "nu_real", "nu_imag"):
        if name not in ds or ds[name].dims != ("accel", "frequency", "ratio", "phase"):
            raise InputError(f"{source}: map lacks the variable {name} over (accel, frequency, ratio, phase)")
        if not np.all(np.isfinite(ds[name].values)):
            raise InputError(f"{source}: map variable {name} holds non-finite values")


def map_kind(ds):
    """The kind (``"one"``, ``"two"``) of a map by its schema attr, or None."""
    return {v: k for k, v in SCHEMAS.items()}.get(ds.attrs.get("schema"))


def check_dfmap(ds, source="map", kind=None):
    """Check a describing-function map completely; return it.

    Parameters
    ----------
    ds : xarray.Dataset
    source : str
        Named in the message.
    kind : {None, "one", "two"}
        The kind required (None: either).

    Raises
    ------
    InputError
        One line naming `source`: not a map (of that kind), another schema version, a missing or
        non-finite variable, a bad axis.
    """
    found = map_kind(ds)
    if found is None or (kind is not None and found != kind):
        want = "describing-function map" if kind in (None, "one") else "two-harmonic describing-function map"
        raise InputError(f"{source} is not a {want} (schema {ds.attrs.get('schema')!r})")
    if int(ds.attrs.get("schema_version", -1)) != SCHEMA_VERSION:
        raise InputError(f"{source}: map schema version {ds.attrs.get('schema_version')} is not {SCHEMA_VERSION}")
    (_check_one if found == "one" else _check_two)(ds, source)
    return ds


def make_dfmap(ds, kind, source="map"):
    """Stamp the schema of `kind` on a built map Dataset (in place) and check it."""
    if kind not in SCHEMAS:
        raise InputError(f"map kind must be one of {', '.join(KINDS)}, got {kind!r}")
    ds.attrs.update(schema=SCHEMAS[kind], schema_version=SCHEMA_VERSION)
    return check_dfmap(ds, source, kind)


__all__ = ["SCHEMA_VERSION", "SCHEMAS", "KINDS", "map_kind", "check_dfmap", "make_dfmap"]
