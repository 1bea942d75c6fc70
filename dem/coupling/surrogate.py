"""Describing-function maps of particle-filled cells (the L1 surrogate).

A honeycomb cell moved harmonically up and down, ``z(t) = Z sin(wt)``, with peak
acceleration ``A = Gamma g``, pushes back on its walls with a force whose first
harmonic is written as an equivalent mass and an equivalent viscous damping::

    F_on_plate = -m_eq z'' - c_eq z'     (first harmonic; complex: F = -(m_eq - i c_eq / w) a)

Both are measured with the cell engine of :mod:`hcdamp.dem.particles` on a grid of
``Gamma`` (peak acceleration in g) x frequency, per particle count (fill fraction),
material and contact model, and stored in the dimensionless form

* ``mass_ratio = m_eq / m`` (1 for a bed that moves with the cell, -> 0 for a bed
  that floats), and
* ``damping_ratio = c_eq / (m w)`` (the dissipated energy per cycle is
  ``2 pi damping_ratio`` times ``1/2 m V^2``, V = A / w the wall's peak velocity),

with ``m`` the particle mass of one cell.  Gravity fixes the scale of the bed's
flight (``g / w^2``), so in this form the maps vary slowly with frequency; they are
interpolated linearly in ``(log Gamma, log f)``.

Assumptions (stated in every map's attrs):

* vertical harmonic wall motion only: the walls' tilt (slopes of the plate, ~3% of
  the deflection at the particles' heights) and its moments are neglected;
* single harmonic: the force's higher harmonics do not feed back on the plate (the
  two-harmonic maps of :mod:`hcdamp.dem.coupling.second_harmonic` add the second);
* gravity along -Z, the cell level with the plate;
* below the smallest ``Gamma`` of a map the bed is held at that ``Gamma``'s values
  (below 1 g the bed rests on the floor and ``mass_ratio`` -> 1); beyond the largest
  ``Gamma`` or outside the frequency range the nearest edge is used and the
  harmonic-balance solver warns.

Maps are xarray Datasets (schema ``describing_function``) written as HDF5 through
h5netcdf.  :func:`load_map` looks for an explicit file, then the user cache
(``platformdirs.user_cache_dir("hcdamp")/maps`` or ``$HCDAMP_CACHE``), then the maps
shipped in ``data/maps/`` (the paper's acrylic particles, Coulomb contact), and
builds (and caches) a missing map on request.  Regenerate the shipped maps (the six
fills of Table 5, the default grid :data:`DEFAULT_GRID`) with::

    hcdamp surrogate build --ship --workers 2
"""

from dataclasses import asdict, dataclass
from importlib import resources
import time
import warnings

import numpy as np
from scipy.interpolate import PchipInterpolator
import xarray as xr

from hcdamp.data import load_materials  # noqa: F401  (kept importable here)
from hcdamp.data.atomic import write_netcdf
from hcdamp.data.constants import G  # noqa: F401
from hcdamp.data.datasets.dfmap import SCHEMA_VERSION, SCHEMAS, check_dfmap
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.mapstore import (check_axes, check_contact, map_filename, open_map,  # noqa: F401
                                          particle_mass_kg, run_points, settled_cells, shipped_map_path,
                                          user_cache_dir)
from hcdamp.dem.coupling.scene import CONTACT_MODELS, FULL_CELL, particles_per_cell  # noqa: F401
from hcdamp.dem.particles.runin import RUN_IN_CYCLES, RUN_IN_G, RUN_IN_HZ, check_run_in

SCHEMA = SCHEMAS["one"]
#: Former private names of the shared helpers (now :mod:`hcdamp.dem.coupling.mapstore`).
_check_contact, _settled_cells = check_contact, settled_cells


def _validate(ds, source):
    """The one-harmonic map contract (:func:`hcdamp.data.datasets.dfmap.check_dfmap`, kind "one")."""
    return check_dfmap(ds, source, "one")
#: The paper's fill fractions of Table 5.
PAPER_FILLS = (0.5, 0.639, 0.75, 0.861, 0.944, 1.0)

ASSUMPTIONS = (
    "vertical harmonic wall motion only (wall tilt and moments neglected); "
    "single harmonic (higher harmonics of the wall force dropped); gravity along -Z; "
    "held at the edge values outside the grid"
)


@dataclass(frozen=True)
class MapGrid:
    """Where and how long the cell engine is run to build a map.

    Attributes
    ----------
    accel_g : tuple of float
        Peak wall accelerations, g (ascending, > 0): log-like spacing 0.3-30 g, densest
        over 1-2.6 g, where the bed lifts off and mu, kappa fall steeply (with 3 points
        there the interpolated kappa was 0.05 off the engine at 500 Hz: BENCHMARKS.md).
    frequency_hz : tuple of float
        Excitation frequencies, Hz (ascending, > 0): whole numbers of 1 us steps per
        cycle, log-spaced over the excited modes (140-880 Hz with particles), with 625 Hz
        between 500 and 1000 Hz, where kappa changes most with frequency.
    cells : int
        Independent cells (own random packing) at each point (8: the packings' chaotic
        scatter is ~±0.05 in mu with 4).
    cycles : int
        Measured vibration cycles per point, in ``blocks`` equal blocks; each block of
        each cell is one sample of the CI (batch means).
    blocks : int
        Blocks per cell.
    rest_cycles : int
        Measured cycles below 1 g (the bed rests on the floor: no scatter to average).
    discard_cycles : int
        Cycles run and dropped after the settled bed starts moving (lift-off transient).
    run_in_g, run_in_hz, run_in_cycles : float, float, int
        Run-in of the shared bed before any point: ``run_in_cycles`` cycles of a pure sine
        of ``run_in_g`` (g) at ``run_in_hz`` (Hz), then settled again (0 cycles: none);
        the defaults are L2's (:mod:`hcdamp.dem.particles.runin`).  From a fresh
        pour, kappa at 500 Hz fell by 0.1-0.4 (1.0-1.5 g) over the first 100-300 cycles,
        so a map measured on cycles 4-20 of a fresh pour over-damps against a bed that has
        been shaken for longer; after the run-in the points stay within their scatter.
    dt_s : float
        DEM time step, s.
    seed : int
        Seed of the cells' random packings (shared by all points of a map, so that
        neighbouring points differ by their physics, not by their packings).
    """

    accel_g: tuple = (0.3, 0.7, 1.0, 1.15, 1.3, 1.5, 1.7, 1.95, 2.2, 2.6, 3.0, 4.0, 5.5, 7.5, 11.0, 16.0, 30.0)
    frequency_hz: tuple = (125.0, 250.0, 500.0, 625.0, 1000.0)
    cells: int = 8
    cycles: int = 16
    blocks: int = 4
    rest_cycles: int = 4
    discard_cycles: int = 4
    run_in_g: float = RUN_IN_G
    run_in_hz: float = RUN_IN_HZ
    run_in_cycles: int = RUN_IN_CYCLES
    dt_s: float = 1.0e-6
    seed: int = 0

    def __post_init__(self):
        check_axes(self, ("accel_g", "frequency_hz"), "map grid")
        if not (isinstance(self.cells, int) and isinstance(self.blocks, int) and self.cells * self.blocks >= 3):
            raise InputError(f"map grid needs cells x blocks >= 3 samples for a confidence interval, "
                             f"got {self.cells!r} x {self.blocks!r}")
        for name in ("cycles", "rest_cycles"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= self.blocks):
                raise InputError(f"map grid {name} must be an integer >= blocks ({self.blocks}), got {v!r}")
        if not (isinstance(self.discard_cycles, int) and self.discard_cycles >= 0 and self.dt_s > 0):
            raise InputError("map grid discard_cycles must be an integer >= 0 and dt_s positive")
        check_run_in(self.run_in_g, self.run_in_hz, self.run_in_cycles, where="map grid run_in_*")

    def measured_cycles(self, accel_g):
        """Cycles measured at `accel_g` (fewer for a bed at rest below 1 g)."""
        return self.rest_cycles if accel_g < 1.0 else self.cycles

    def particle_steps(self, n_particles):
        """Particle-steps the grid costs for `n_particles` per cell (settling excluded)."""
        total = 0.0
        for a in self.accel_g:
            for f in self.frequency_hz:
                total += (self.measured_cycles(a) + self.discard_cycles) / (f * self.dt_s)
        total += self.run_in_cycles / (self.run_in_hz * self.dt_s)
        return total * self.cells * n_particles


DEFAULT_GRID = MapGrid()



def _point(task):
    """Run the settled cells at one grid point; first-harmonic wall force per cell and block.

    The engine's ``Fz`` is the force of the particles on the walls (a resting bed
    gives ``-m g``); against ``w = Z sin(wt)``: ``m_eq = F_sin / A`` and
    ``c_eq = -F_cos / V`` (A = w^2 Z, V = w Z) with ``F_sin, F_cos`` the first-harmonic
    coefficients of ``Fz`` minus its block mean.
    """
    ens, f, a, grid = task
    ens = ens.copy()
    t0 = time.process_time()
    w = 2.0 * np.pi * f
    accel = a * G
    amp = accel / w**2
    spc = 1.0 / (f * grid.dt_s)
    ens.run_harmonic(amp, w, int(round(grid.discard_cycles * spc)))
    cycles = grid.measured_cycles(a)
    mass, damp, power = [], [], []
    for _ in range(grid.blocks):
        s0 = ens.step_count
        nsteps = int(round(cycles / grid.blocks * spc))
        e0 = ens.accumulated()["wall_work"].values
        proj = ens.run_harmonic(amp, w, nsteps)
        T = nsteps * grid.dt_s
        t = (s0 + np.arange(1, nsteps + 1)) * grid.dt_s  # the kernel's sample times
        mean = proj[:, 2] / T
        fs = 2.0 / T * (proj[:, 0] - mean * grid.dt_s * np.sin(w * t).sum())
        fc = 2.0 / T * (proj[:, 1] - mean * grid.dt_s * np.cos(w * t).sum())
        mass.append(fs / accel)
        damp.append(-fc / (w * amp))
        power.append((ens.accumulated()["wall_work"].values - e0) / T)
    ens.check_health()
    return dict(mass=np.ravel(mass), damping=np.ravel(damp), power=np.ravel(power),
                cpu_s=time.process_time() - t0,
                particle_steps=float(ens.particle_steps * (ens.step_count)))


def _mean_ci(samples, confidence=0.95):
    from scipy import stats

    x = np.asarray(samples, float)
    m = x.mean()
    half = stats.t.ppf(0.5 + confidence / 2, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    return m, (m - half, m + half)


def build_map(fill, material="acrylic", contact="coulomb", grid=DEFAULT_GRID, workers=1, progress=False,
              modulus_scale=1.0):
    """Compute a describing-function map with the cell engine.

    The cells are poured, settled under gravity, run in and settled again, once; every
    grid point starts from that state, drops ``grid.discard_cycles`` cycles and measures the first
    harmonic of the wall force over ``grid.blocks`` blocks per cell.  The 95%
    confidence intervals are Student-t intervals over the ``cells x blocks`` samples.

    Parameters
    ----------
    fill : float
        Nominal fill fraction in (0, 1]; ``N = round(36 F)`` particles per cell.
    material : str
        Particle material (Table 2).
    contact : {"coulomb", "mindlin"}
        Tangential contact model.
    grid : MapGrid
        Accelerations, frequencies, cells and duration per point.
    workers : int
        Processes running grid points in parallel.
    progress : bool
        Show a tqdm progress bar on stderr.
    modulus_scale : float
        Factor on the spheres' Young's modulus (1: Table 2).  Studies only (a stiffer
        contact at the same load, e.g. a roughness stiffness floor); the map records it.

    Returns
    -------
    xarray.Dataset
        Schema ``describing_function`` over ``accel`` (g) and ``frequency`` (Hz):
        ``mass_ratio``, ``damping_ratio`` and their ``*_ci`` (over ``bound`` =
        lo, hi; 95%), ``power`` (W per cell, from the walls' work) with ``power_ci``,
        ``cpu_s``; attrs with the particles per cell, particle mass per cell, grid,
        cost and assumptions.
    """
    n = particles_per_cell(fill)
    if n == 0:
        raise InputError("fill fraction 0 has no particles: the bare plate needs no describing function")
    _check_contact(contact)
    if not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"workers must be a positive integer, got {workers!r}")
    if not (np.isfinite(modulus_scale) and modulus_scale > 0):
        raise InputError(f"modulus scale must be positive, got {modulus_scale!r}")
    m_cell = n * particle_mass_kg(material)
    accel = np.asarray(grid.accel_g, float)
    freq = np.asarray(grid.frequency_hz, float)
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    # impact speeds reach about twice the wall's peak velocity (bed and wall approaching)
    v_max = 2.0 * float(np.max(accel[:, None] * G / (2 * np.pi * freq[None, :])))
    ens = _settled_cells(n, material, contact, grid, impact_speed=v_max, modulus_scale=float(modulus_scale))
    tasks = [(ens, float(f), float(a), grid) for a in accel for f in freq]
    results = run_points(_point, tasks, workers, progress, f"map N={n}")
    shape = (accel.size, freq.size)
    omega = 2.0 * np.pi * freq[None, :]
    out = {}
    for key, scale in (("mass", m_cell * np.ones(shape)), ("damping", m_cell * omega * np.ones(shape)),
                       ("power", np.ones(shape))):
        stats = [_mean_ci(r[key]) for r in results]
        out[key] = np.array([s[0] for s in stats]).reshape(shape) / scale
        out[key + "_ci"] = np.array([s[1] for s in stats]).reshape(shape + (2,)) / scale[..., None]
    dims, dims_b = ("accel", "frequency"), ("accel", "frequency", "bound")
    return xr.Dataset(
        {
            "mass_ratio": (dims, out["mass"], {"units": "1", "long_name": "m_eq / m"}),
            "mass_ratio_ci": (dims_b, out["mass_ci"], {"units": "1"}),
            "damping_ratio": (dims, out["damping"], {"units": "1", "long_name": "c_eq / (m omega)"}),
            "damping_ratio_ci": (dims_b, out["damping_ci"], {"units": "1"}),
            "power": (dims, out["power"], {"units": "W", "long_name": "mean power per cell (wall work)"}),
            "power_ci": (dims_b, out["power_ci"], {"units": "W"}),
            "cpu_s": (dims, np.array([r["cpu_s"] for r in results]).reshape(shape), {"units": "s"}),
        },
        coords={
            "accel": ("accel", accel, {"units": "g", "long_name": "peak wall acceleration"}),
            "frequency": ("frequency", freq, {"units": "Hz"}),
            "bound": ["lo", "hi"],
        },
        attrs={
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION,
            "fill_fraction": float(fill),
            "particles_per_cell": n,
            "particle_mass_per_cell_kg": m_cell,
            "material": material,
            "contact": contact if modulus_scale == 1.0 else f"{contact}, Young's modulus x {modulus_scale:g}",
            "modulus_scale": float(modulus_scale),
            "confidence": 0.95,
            "assumptions": ASSUMPTIONS,
            "wall_time_s": time.perf_counter() - wall0,
            "cpu_s": time.process_time() - cpu0 + float(sum(r["cpu_s"] for r in results)) * (workers > 1),
            "particle_steps": float(sum(r["particle_steps"] for r in results)),
            "workers": workers,
            **{f"grid_{k}": (list(v) if isinstance(v, tuple) else v) for k, v in asdict(grid).items()},
        },
    )


def write_map(ds, path):
    """Write a map atomically (HDF5 through h5netcdf)."""
    _validate(ds, str(path))
    write_netcdf(ds, path)


def read_map(path):
    """Read and validate a map file.

    Raises
    ------
    InputError
        If the file is not a describing-function map of this schema version.
    """
    return open_map(path, _validate)


def load_map(fill, material="acrylic", contact="coulomb", path=None, build=False, grid=DEFAULT_GRID, workers=1):
    """Return the describing-function map for a fill fraction.

    Looks for `path` if given, else the user cache, else the shipped maps; builds
    (and writes to the user cache) a missing map only if `build`.  A cached map built
    before the run-in protocol (no ``grid_run_in_cycles`` attribute) is ignored with a
    warning.

    Raises
    ------
    InputError
        If no map exists and `build` is False, or a file is not a valid map.
    """
    if path is not None:
        return read_map(path)
    n = particles_per_cell(fill)
    if n == 0:
        raise InputError("fill fraction 0 has no particles: the bare plate needs no describing function")
    _check_contact(contact)
    name = map_filename(n, material, contact)
    cached = user_cache_dir() / name
    if cached.is_file():
        ds = read_map(cached)
        if "grid_run_in_cycles" in ds.attrs:
            return ds
        warnings.warn(f"{cached} was built before the beds were run in (it over-damps near lift-off) "
                      f"and is ignored; rebuild it with: hcdamp surrogate build --fill {fill:g}",
                      UserWarning, stacklevel=2)
    shipped = shipped_map_path(n, material, contact)
    if shipped is not None:
        with resources.as_file(shipped) as p:
            return read_map(p)
    if not build:
        raise InputError(
            f"no describing-function map for {n} {material} particles per cell ({contact}); "
            f"build it with: hcdamp surrogate build --fill {fill:g} --material {material} --contact {contact}"
        )
    ds = build_map(fill, material, contact, grid=grid, workers=workers)
    write_map(ds, cached)
    return ds


class DescribingFunction:
    """Interpolated equivalent mass and damping of one cell from a map.

    Parameters
    ----------
    ds : xarray.Dataset
        A ``describing_function`` map.
    bound : {"mean", "lo", "hi"}
        Which damping estimate to use: the mean or an end of its confidence interval
        (for propagating the map's uncertainty).
    """

    def __init__(self, ds, bound="mean"):
        _validate(ds, "describing function")
        if bound not in ("mean", "lo", "hi"):
            raise InputError(f"bound must be mean, lo or hi, got {bound!r}")
        self.ds = ds
        self.bound = bound
        self.mass_kg = float(ds.attrs["particle_mass_per_cell_kg"])
        self.log_accel = np.log(ds["accel"].values)
        self.log_freq = np.log(ds["frequency"].values)
        mu = ds["mass_ratio"].values
        kappa = ds["damping_ratio"].values
        if bound != "mean":
            kappa = ds["damping_ratio_ci"].sel(bound=bound).values
            # the damped bed's dynamic mass moves with its damping: take the matching mass bound
            mu = ds["mass_ratio_ci"].sel(bound="lo" if bound == "hi" else "hi").values
        table = np.concatenate([mu, -kappa], axis=1)  # real and imaginary parts of mu - i kappa
        # monotone cubic in log-amplitude: continuous slope for Newton's method, no overshoot
        self._value = PchipInterpolator(self.log_accel, table, axis=0, extrapolate=False)
        self._slope = self._value.derivative()
        self._nf = self.log_freq.size

    @property
    def accel_range_g(self):
        return float(np.exp(self.log_accel[0])), float(np.exp(self.log_accel[-1]))

    @property
    def frequency_range_hz(self):
        return float(np.exp(self.log_freq[0])), float(np.exp(self.log_freq[-1]))

    def dynamic_mass_ratio(self, accel_g, frequency_hz):
        """``(m_eq - i c_eq / w) / m`` and its derivative with respect to ``accel_g``.

        Monotone cubic (PCHIP) in ``log Gamma``, linear in ``log f``, held at the edge
        values outside the grid.

        Parameters
        ----------
        accel_g : array_like
            Peak acceleration amplitudes, g (any shape).
        frequency_hz : array_like
            Frequencies, Hz (broadcast against `accel_g`).

        Returns
        -------
        value, derivative : numpy.ndarray
            Complex, dimensionless; derivative in 1/g (zero outside the grid in Gamma).
        """
        la = np.log(np.maximum(np.asarray(accel_g, float), 1e-300))
        lf = np.log(np.asarray(frequency_hz, float))
        la, lf = np.broadcast_arrays(la, lf)
        shape = la.shape
        la, lf = la.ravel(), lf.ravel()
        lo, hi = self.log_accel[0], self.log_accel[-1]
        inside = (la >= lo) & (la <= hi)
        lc = np.clip(la, lo, hi)
        val = self._value(lc)
        der = self._slope(lc) * inside[:, None] / np.exp(la)[:, None]
        j = np.clip(np.searchsorted(self.log_freq, lf) - 1, 0, self._nf - 2)
        t = np.clip((lf - self.log_freq[j]) / (self.log_freq[j + 1] - self.log_freq[j]), 0.0, 1.0)
        rows = np.arange(la.size)

        def mix(arr):
            re = arr[rows, j] * (1 - t) + arr[rows, j + 1] * t
            im = arr[rows, self._nf + j] * (1 - t) + arr[rows, self._nf + j + 1] * t
            return (re + 1j * im).reshape(shape)

        return mix(val), mix(der)


def rigid_map(fill, material="acrylic", accel_g=(0.1, 100.0), frequency_hz=(1.0, 1.0e4)):
    """A map of particles rigidly attached (``mass_ratio`` 1, no damping): the L0 limit.

    Used to check the harmonic-balance solver against the linear added-mass model.
    """
    n = particles_per_cell(fill)
    shape = (len(accel_g), len(frequency_hz))
    zeros = np.zeros(shape + (2,))
    return xr.Dataset(
        {
            "mass_ratio": (("accel", "frequency"), np.ones(shape)),
            "mass_ratio_ci": (("accel", "frequency", "bound"), zeros + 1.0),
            "damping_ratio": (("accel", "frequency"), np.zeros(shape)),
            "damping_ratio_ci": (("accel", "frequency", "bound"), zeros),
        },
        coords={"accel": list(accel_g), "frequency": list(frequency_hz), "bound": ["lo", "hi"]},
        attrs={
            "schema": SCHEMA, "schema_version": SCHEMA_VERSION, "fill_fraction": float(fill),
            "particles_per_cell": n, "particle_mass_per_cell_kg": n * particle_mass_kg(material),
            "material": material, "contact": "rigid", "assumptions": "particles rigidly attached (L0 limit)",
        },
    )


__all__ = [
    "ASSUMPTIONS", "DEFAULT_GRID", "DescribingFunction", "FULL_CELL", "G", "MapGrid", "PAPER_FILLS",
    "build_map", "check_axes", "load_map", "map_filename", "open_map", "particle_mass_kg", "read_map",
    "rigid_map", "run_points", "shipped_map_path", "user_cache_dir", "write_map",
]
