"""Where describing-function maps live and the cell set-up both map families share.

Storage (a map file is HDF5 through h5netcdf, checked by the DF-map contract
:mod:`hcdamp.data.datasets.dfmap`): file names, the user cache (``$HCDAMP_CACHE`` or
platformdirs'), the maps shipped in ``data/maps``, reading.  Building: the poured, settled and
run-in cells a map starts from, the particle mass, the axis checks and the parallel map over
grid points.  The single- and two-harmonic families (:mod:`hcdamp.dem.coupling.surrogate`,
:mod:`hcdamp.dem.coupling.second_harmonic`) both import this module and not each other's
private helpers; :mod:`hcdamp.dem.coupling.maps` is the one interface over both.
"""

from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from importlib import resources
import os
from pathlib import Path

import numpy as np
import xarray as xr

from hcdamp.data import load_materials
from hcdamp.data.constants import G
from hcdamp.data.datasets.dfmap import check_dfmap
from hcdamp.data.errors import InputError
from hcdamp.dem.particles.contact import CONTACT_MODELS


def check_axes(grid, names, where):
    """Raise InputError unless each attribute `names` of `grid` holds >= 2 positive ascending numbers."""
    for name in names:
        v = np.asarray(getattr(grid, name), dtype=float)
        if v.ndim != 1 or v.size < 2 or not np.all(np.isfinite(v)) or np.any(v <= 0) or np.any(np.diff(v) <= 0):
            raise InputError(f"{where} {name} must hold at least two positive ascending numbers, got {v.tolist()}")


def particle_mass_kg(material):
    """Mass of one particle of `material` (Table 2), kg."""
    mats = load_materials()
    if material not in mats or mats[material].radius_m is None:
        known = ", ".join(k for k, v in mats.items() if v.radius_m is not None)
        raise InputError(f"unknown particle material {material!r}; known: {known}")
    return mats[material].sphere_mass_kg


def check_contact(contact):
    """Raise InputError unless `contact` is a contact model name."""
    if contact not in CONTACT_MODELS:
        raise InputError(f"contact model must be one of {', '.join(CONTACT_MODELS)}, got {contact!r}")


def settled_cells(n, material, contact, grid, impact_speed, modulus_scale=1.0):
    """The map's initial state: ``grid.cells`` cells of `n` spheres poured, settled, run in
    (``grid.run_in_*``) and settled again (the spheres' Young's modulus times `modulus_scale`)."""
    from hcdamp.dem.particles.engine import CellEnsemble, default_contact

    mats = load_materials()
    particle = mats[material]
    if modulus_scale != 1.0:
        particle = replace(particle, youngs_modulus_pa=particle.youngs_modulus_pa * modulus_scale)
    model = default_contact(contact, particle=particle)
    ens = CellEnsemble(n, cells=grid.cells, contact=model, dt=grid.dt_s, impact_speed=impact_speed,
                       gravity=G, seed=grid.seed)
    ens.settle()
    ens.run_in(grid.run_in_g, grid.run_in_hz, grid.run_in_cycles)
    return ens


def run_points(point, tasks, workers, progress, desc):
    """``[point(t) for t in tasks]`` on `workers` processes, with a tqdm bar labelled `desc` if `progress`."""
    def collect(results):
        if not progress:
            return list(results)
        from tqdm import tqdm

        return list(tqdm(results, total=len(tasks), desc=desc, unit="point"))

    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            return collect(pool.map(point, tasks))
    return collect(map(point, tasks))


def map_filename(n_particles, material="acrylic", contact="coulomb"):
    """File name of the map for `n_particles` per cell, e.g. ``acrylic_coulomb_n27.h5``."""
    return f"{material}_{contact}_n{int(n_particles):02d}.h5"


def user_cache_dir():
    """Folder of the user's map cache (``$HCDAMP_CACHE`` or platformdirs' cache)/maps."""
    root = os.environ.get("HCDAMP_CACHE")
    if not root:
        import platformdirs

        root = platformdirs.user_cache_dir("hcdamp")
    return Path(root) / "maps"


def open_map(path, validate=None):
    """Read an HDF5 map file into memory, checked by ``validate(ds, source)`` (default:
    :func:`hcdamp.data.datasets.dfmap.check_dfmap`, either kind).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    InputError
        If the file is not readable HDF5, or not a map of the expected schema version.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(2, "No such file", str(path))
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise InputError(f"{path} is not a readable HDF5 map ({exc.__class__.__name__})") from None
    return (validate or check_dfmap)(ds, str(path))


def shipped_map_path(n_particles, material="acrylic", contact="coulomb", filename=map_filename):
    """The shipped map's resource (a Traversable; `filename` names it) or None if none is shipped."""
    res = resources.files("hcdamp.data").joinpath("maps", filename(n_particles, material, contact))
    return res if res.is_file() else None


__all__ = ["check_axes", "particle_mass_kg", "check_contact", "settled_cells", "run_points", "map_filename",
           "user_cache_dir", "open_map", "shipped_map_path"]
