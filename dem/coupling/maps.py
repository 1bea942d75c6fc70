"""One interface to the describing-function maps of both families (one and two harmonics).

A map is found by kind, fill, material and contact model in one order (the registry): an
explicit `path`, else the user cache (:func:`hcdamp.dem.coupling.mapstore.user_cache_dir`), else the
maps shipped in ``data/maps``; missing, it is built (minutes to hours on the cell engine) and
cached only if asked.  Every map read is checked by the contract
(:func:`hcdamp.data.datasets.dfmap.check_dfmap`).

=========  ==============================================  ================================
kind       family (build, interpolation)                   file
=========  ==============================================  ================================
``"one"``  :mod:`hcdamp.dem.coupling.surrogate`            ``acrylic_coulomb_n27.h5``
``"two"``  :mod:`hcdamp.dem.coupling.second_harmonic`      ``acrylic_coulomb_n27_2h.h5``
=========  ==============================================  ================================
"""

from hcdamp.data.datasets.dfmap import KINDS, map_kind
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling import second_harmonic, surrogate
from hcdamp.dem.coupling.mapstore import shipped_map_path, user_cache_dir
from hcdamp.dem.coupling.scene import particles_per_cell

#: kind -> (family module, file name function).
REGISTRY = {"one": (surrogate, surrogate.map_filename), "two": (second_harmonic, second_harmonic.map_filename_2h)}


def _family(kind):
    if kind not in REGISTRY:
        raise InputError(f"map kind must be one of {', '.join(KINDS)}, got {kind!r}")
    return REGISTRY[kind]


def find_map(fill, material="acrylic", contact="coulomb", kind="one"):
    """Where the map of that kind would be read from, without reading it.

    Returns
    -------
    where : {"cache", "shipped", None}
    location : pathlib.Path, importlib.resources Traversable or None
    """
    _, filename = _family(kind)
    n = particles_per_cell(fill)
    cached = user_cache_dir() / filename(n, material, contact)
    if cached.is_file():
        return "cache", cached
    shipped = shipped_map_path(n, material, contact, filename=filename)
    return ("shipped", shipped) if shipped is not None else (None, None)


def load_map(fill, material="acrylic", contact="coulomb", *, kind="one", path=None, build=False, **build_options):
    """The describing-function map of `kind` for a fill fraction (module docstring for the order).

    Parameters
    ----------
    fill : float
        Nominal fill fraction (``round(36 F)`` particles per cell).
    material, contact : str
    kind : {"one", "two"}
        One- or two-harmonic map.
    path : path, optional
        Read this file instead (checked to be a map of `kind`).
    build : bool
        Build and cache a missing map (``build_options`` go to the family's ``build_map``).

    Raises
    ------
    InputError
        No map and not `build` (the message gives the build command), or a file that is not a
        map of `kind`.
    """
    family, filename = _family(kind)
    if path is not None:
        return family.read_map(path)
    if kind == "one":
        return surrogate.load_map(fill, material, contact, build=build, **build_options)
    try:
        return second_harmonic.load_map(fill, material, contact)
    except InputError:
        if not build:
            raise
    ds = second_harmonic.build_map(fill, material, contact, **build_options)
    second_harmonic.write_map(ds, user_cache_dir() / filename(particles_per_cell(fill), material, contact))
    return ds


def describing_function(ds, bound="mean"):
    """The interpolating function of a map of either kind.

    Returns
    -------
    surrogate.DescribingFunction or second_harmonic.SecondHarmonicFunction
        (`bound` applies to the one-harmonic map's damping estimate.)
    """
    kind = map_kind(ds)
    if kind == "one":
        return surrogate.DescribingFunction(ds, bound=bound)
    if kind == "two":
        return second_harmonic.SecondHarmonicFunction(ds)
    raise InputError(f"not a describing-function map (schema {ds.attrs.get('schema')!r})")


__all__ = ["REGISTRY", "KINDS", "find_map", "load_map", "describing_function"]
