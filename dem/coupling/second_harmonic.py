"""Two-harmonic describing functions of particle-filled cells (L1 with ``harmonics = 2``).

A flying bed hits its walls once per cycle, so its wall force carries a strong second
harmonic; where ``2 f`` falls on a lightly damped plate mode that the patch drives, the
walls then move with a second harmonic of their own, and that changes what the bed
does at the first.  Measured on the cell engine (75% fill, run-in beds, 452 Hz, 2.2 g):
a second harmonic of the wall acceleration equal to the first moves ``kappa`` from 0.68 to
0.44-0.68 and ``mu`` from 0.34 to 0.05-0.55, depending on its phase.

Here the cell is moved with the wall acceleration ``Re[a1 e^{iwt} + a2 e^{2iwt}]`` and
the wall force's first two harmonics are recorded as::

    F1 = -m d1 a1,            d1 = mu - i kappa          (as the single-harmonic maps)
    F2 = -m nu a1^2 / |a1|                               (nu: dimensionless, complex)

both functions of ``|a1|`` (g), ``f`` and the second harmonic's relative amplitude and
phase ``z = (a2 / a1^2) |a1|`` (``|z| = |a2| / |a1|``; ``arg z = arg a2 - 2 arg a1`` is
invariant under a shift of time).  Maps hold them on a grid of ``|a1|`` x ``f`` x
``|z|`` x ``arg z``; :class:`SecondHarmonicFunction` interpolates them, multilinear in
``(log |a1|, log f, |z|, arg z)``, periodic in the phase.  They are used as a
*correction* of the single-harmonic map of the same fill, ``d1 = d1_map(|a1|, f) +
[d1(|a1|, f, z) - d1(|a1|, f, 0)]``, so that with no second harmonic L1 is unchanged and
the correction's own map noise at ``z = 0`` cancels.

Assumptions: those of the single-harmonic maps (vertical wall motion, gravity along
-Z), the third and higher harmonics dropped, edge values held outside the grid (the
solver warns beyond the largest ``|z|``).  Regenerate the shipped maps (50, 75 and 86.1%
fill; 9-17 min each on 2 cores) with::

    hcdamp surrogate build --harmonics 2 --fill 0.5 0.75 0.861 --ship --workers 2
"""

from dataclasses import asdict, dataclass
from importlib import resources
import time

import numpy as np
import xarray as xr

from hcdamp.data.atomic import write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.data.constants import G
from hcdamp.dem.coupling.scene import particles_per_cell
from hcdamp.data.datasets.dfmap import SCHEMA_VERSION, SCHEMAS, check_dfmap
from hcdamp.dem.coupling.mapstore import (check_axes, check_contact, map_filename, open_map, particle_mass_kg,
                                          run_points, settled_cells, shipped_map_path, user_cache_dir)
from hcdamp.dem.particles.runin import RUN_IN_CYCLES, RUN_IN_G, RUN_IN_HZ, check_run_in

SCHEMA = SCHEMAS["two"]

ASSUMPTIONS = (
    "vertical wall motion with two harmonics (wall tilt and moments neglected); third and higher "
    "harmonics of motion and force dropped; gravity along -Z; held at the edge values outside the grid"
)


@dataclass(frozen=True)
class SecondHarmonicGrid:
    """Where and how long the cell engine is run to build a two-harmonic map.

    Attributes
    ----------
    accel_g : tuple of float
        First-harmonic peak wall accelerations ``|a1|``, g (ascending, > 0).  At 0.5 g the bed
        rests unless ``|a1| (1 + |z|)`` passes 1 g, so the correction is near zero there and
        the edge value held below it.
    frequency_hz : tuple of float
        Fundamental frequencies, Hz (ascending, > 0; whole numbers of 1 us steps per cycle):
        one near each group of excited modes with particles ((1,1) at 155 Hz; (3,1) and (1,3)
        at 450-600 Hz; (3,3) at 870 Hz).  With 400 and 800 Hz only, the (1,1) correction held
        at its 400 Hz values under-predicted L2's second harmonic there (0.19-0.39 against
        0.31-0.61 at 1Z) and moved L1's (1,1) damping away from L2 (-8% to -12%).
    ratio : tuple of float
        ``|z| = |a2| / |a1|`` (ascending, starting at 0).  L2 measured up to 1.14 at a sensor
        on the low flank of (3,1) at 75% fill.
    phases : int
        Equally spaced values of ``arg z`` over a turn.
    cells, cycles, discard_cycles : int
        Independent cells (own packing) per point, measured and dropped cycles.
    run_in_g, run_in_hz, run_in_cycles : float, float, int
        Run-in of the shared bed (as :class:`hcdamp.dem.coupling.surrogate.MapGrid`).
    dt_s : float
        DEM time step, s.
    seed : int
        Seed of the cells' random packings.
    """

    accel_g: tuple = (0.5, 0.8, 1.0, 1.3, 1.7, 2.2, 3.0, 4.0, 6.0)
    frequency_hz: tuple = (160.0, 400.0, 800.0)
    ratio: tuple = (0.0, 0.5, 1.0, 1.5)
    phases: int = 8
    cells: int = 8
    cycles: int = 16
    discard_cycles: int = 4
    run_in_g: float = RUN_IN_G
    run_in_hz: float = RUN_IN_HZ
    run_in_cycles: int = RUN_IN_CYCLES
    dt_s: float = 1.0e-6
    seed: int = 0

    def __post_init__(self):
        check_axes(self, ("accel_g", "frequency_hz"), "two-harmonic grid")
        r = np.asarray(self.ratio, float)
        if r.ndim != 1 or r.size < 2 or r[0] != 0.0 or np.any(np.diff(r) <= 0) or not np.all(np.isfinite(r)):
            raise InputError(f"two-harmonic grid ratio must start at 0 and ascend, got {r.tolist()}")
        if not (isinstance(self.phases, int) and self.phases >= 3):
            raise InputError(f"two-harmonic grid needs at least 3 phases, got {self.phases!r}")
        if not (isinstance(self.cells, int) and self.cells >= 3 and isinstance(self.cycles, int) and self.cycles >= 1
                and isinstance(self.discard_cycles, int) and self.discard_cycles >= 0 and self.dt_s > 0):
            raise InputError("two-harmonic grid needs >= 3 cells, >= 1 measured cycle, discard >= 0, dt > 0")
        check_run_in(self.run_in_g, self.run_in_hz, self.run_in_cycles, where="two-harmonic grid run_in_*")

    @property
    def phase_rad(self):
        """``arg z`` values, rad: ``2 pi k / phases``."""
        return 2.0 * np.pi * np.arange(self.phases) / self.phases


DEFAULT_GRID = SecondHarmonicGrid()


def wall_motion(harmonics, omega, t, dt):
    """Kinematics rows (steps, 6) of a vertical multi-harmonic wall motion.

    The wall acceleration is ``Re[sum_k a_k e^{i k w t}]`` (m/s^2, ``harmonics = (a_1, a_2,
    ...)``): the displacement is written at the step times `t`, the velocity half a step
    earlier (the engine's leapfrog convention, as in :func:`hcdamp.dem.particles.kernels.run_harmonic`).
    """
    kin = np.zeros((t.size, 6))
    th = t - 0.5 * dt
    for k, a in enumerate(harmonics, start=1):
        kin[:, 0] += (-a / (k * omega) ** 2 * np.exp(1j * k * omega * t)).real
        kin[:, 3] += (a / (1j * k * omega) * np.exp(1j * k * omega * th)).real
    return kin


def harmonics_of_force(fz, t, omega, dt):
    """First and second complex harmonics (N) of the wall force series `fz` (steps, cells).

    ``fz ~ mean + Re[F1 e^{i w t} + F2 e^{2 i w t}]`` over whole cycles.
    """
    T = t.size * dt
    x = fz - fz.mean(axis=0)
    return tuple(2.0 / T * dt * (x * np.exp(-1j * k * omega * t)[:, None]).sum(axis=0) for k in (1, 2))


def _point(task):
    """Run copies of the settled cells at one ``(|a1|, f, z)``; per-cell d1 and nu."""
    ens, f, a1_g, z, grid, m_cell = task
    ens = ens.copy()
    t0 = time.process_time()
    w = 2.0 * np.pi * f
    a1 = a1_g * G
    a2 = z * a1
    spc = 1.0 / (f * grid.dt_s)
    s0 = 0
    for cycles in (grid.discard_cycles, grid.cycles):
        ns = int(round(cycles * spc))
        if ns == 0:
            continue
        t = (s0 + np.arange(1, ns + 1)) * grid.dt_s
        reaction = ens.run_prescribed(wall_motion((a1, a2), w, t, grid.dt_s))
        s0 += ns
    ens.check_health()
    F1, F2 = harmonics_of_force(reaction[:, :, 0], t, w, grid.dt_s)
    return dict(d1=-F1 / (m_cell * a1), nu=-F2 / (m_cell * a1), cpu_s=time.process_time() - t0)


def build_map(fill, material="acrylic", contact="coulomb", grid=DEFAULT_GRID, workers=1, progress=False):
    """Compute a two-harmonic describing-function map with the cell engine.

    Every point starts from the same poured, settled, run-in bed (as the single-harmonic
    maps), drops ``grid.discard_cycles`` cycles and measures ``grid.cycles``.

    Returns
    -------
    xarray.Dataset
        Schema ``describing_function_2h`` over ``accel`` (g), ``frequency`` (Hz),
        ``ratio`` (``|z|``) and ``phase`` (``arg z``, rad): ``mass_ratio``, ``damping_ratio``
        (``d1 = mu - i kappa``), ``nu_real``, ``nu_imag`` (``nu``) and their standard errors
        over the cells (``*_se``), ``cpu_s``; attrs with the particles, grid and cost.
    """
    n = particles_per_cell(fill)
    if n == 0:
        raise InputError("fill fraction 0 has no particles: the bare plate needs no describing function")
    check_contact(contact)
    if not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"workers must be a positive integer, got {workers!r}")
    m_cell = n * particle_mass_kg(material)
    accel = np.asarray(grid.accel_g, float)
    freq = np.asarray(grid.frequency_hz, float)
    ratio = np.asarray(grid.ratio, float)
    phase = grid.phase_rad
    wall0, cpu0 = time.perf_counter(), time.process_time()
    peak = accel[:, None] * (1.0 + ratio.max()) * G / (2 * np.pi * freq[None, :])
    ens = settled_cells(n, material, contact, grid, impact_speed=2.0 * float(peak.max()))
    keys = [(a, f, r, p) for a in accel for f in freq for r in ratio for p in (phase if r > 0 else phase[:1])]
    tasks = [(ens, float(f), float(a), complex(r * np.exp(1j * p)), grid, m_cell) for a, f, r, p in keys]
    results = run_points(_point, tasks, workers, progress, f"2-harmonic map N={n}")
    shape = (accel.size, freq.size, ratio.size, phase.size)
    out = {k: np.zeros(shape) for k in ("mass_ratio", "damping_ratio", "nu_real", "nu_imag", "cpu_s")}
    se = {k: np.zeros(shape) for k in ("mass_ratio", "damping_ratio", "nu")}
    index = {(a, f, r): (i, j, k) for i, a in enumerate(accel) for j, f in enumerate(freq) for k, r in enumerate(ratio)}
    for (a, f, r, p), res in zip(keys, results):
        i, j, k = index[(a, f, r)]
        cols = slice(None) if r == 0 else int(np.argmin(np.abs(phase - p)))
        d1, nu = res["d1"], res["nu"]
        n_s = np.sqrt(d1.size)
        for name, v in (("mass_ratio", d1.real), ("damping_ratio", -d1.imag), ("nu_real", nu.real),
                        ("nu_imag", nu.imag)):
            out[name][i, j, k, cols] = v.mean()
        out["cpu_s"][i, j, k, cols] = res["cpu_s"]
        se["mass_ratio"][i, j, k, cols] = d1.real.std(ddof=1) / n_s
        se["damping_ratio"][i, j, k, cols] = d1.imag.std(ddof=1) / n_s
        se["nu"][i, j, k, cols] = np.abs(nu - nu.mean()).std(ddof=1) / n_s
    dims = ("accel", "frequency", "ratio", "phase")
    long = {"mass_ratio": "Re d1 = m_eq / m", "damping_ratio": "-Im d1 = c_eq / (m omega)",
            "nu_real": "Re nu, F2 = -m nu a1^2/|a1|", "nu_imag": "Im nu", "cpu_s": "cell-engine CPU per point"}
    data = {k: (dims, v, {"units": "s" if k == "cpu_s" else "1", "long_name": long[k]}) for k, v in out.items()}
    data.update({f"{k}_se": (dims, v, {"units": "1", "long_name": "standard error over the cells"})
                 for k, v in se.items()})
    return xr.Dataset(
        data,
        coords={
            "accel": ("accel", accel, {"units": "g", "long_name": "first-harmonic peak wall acceleration"}),
            "frequency": ("frequency", freq, {"units": "Hz"}),
            "ratio": ("ratio", ratio, {"units": "1", "long_name": "|a2| / |a1|"}),
            "phase": ("phase", phase, {"units": "rad", "long_name": "arg a2 - 2 arg a1"}),
        },
        attrs={
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION,
            "fill_fraction": float(fill),
            "particles_per_cell": n,
            "particle_mass_per_cell_kg": m_cell,
            "material": material,
            "contact": contact,
            "assumptions": ASSUMPTIONS,
            "wall_time_s": time.perf_counter() - wall0,
            "cpu_s": time.process_time() - cpu0 + float(out["cpu_s"].sum()) * (workers > 1),
            "workers": workers,
            **{f"grid_{k}": (list(v) if isinstance(v, tuple) else v) for k, v in asdict(grid).items()},
        },
    )


def map_filename_2h(n_particles, material="acrylic", contact="coulomb"):
    """File name of the two-harmonic map, e.g. ``acrylic_coulomb_n27_2h.h5``."""
    return map_filename(n_particles, material, contact).replace(".h5", "_2h.h5")


def _validate(ds, source):
    """The two-harmonic map contract (:func:`hcdamp.data.datasets.dfmap.check_dfmap`, kind "two")."""
    return check_dfmap(ds, source, "two")


def write_map(ds, path):
    """Write a two-harmonic map atomically (HDF5 through h5netcdf)."""
    _validate(ds, str(path))
    write_netcdf(ds, path)


def read_map(path):
    """Read and validate a two-harmonic map file."""
    return open_map(path, _validate)


def load_map(fill, material="acrylic", contact="coulomb", path=None):
    """The two-harmonic map of a fill: `path`, else the user cache, else the shipped one.

    Raises
    ------
    InputError
        If there is none (with the command that builds it).
    """
    if path is not None:
        return read_map(path)
    n = particles_per_cell(fill)
    name = map_filename_2h(n, material, contact)
    cached = user_cache_dir() / name
    if cached.is_file():
        return read_map(cached)
    shipped = shipped_map_path(n, material, contact, filename=map_filename_2h)
    if shipped is not None:
        with resources.as_file(shipped) as p:
            return read_map(p)
    raise InputError(f"no two-harmonic map for {n} {material} particles per cell ({contact}); build it with: "
                     f"hcdamp surrogate build --harmonics 2 --fill {fill:g} --material {material} --contact {contact}")


def _weights(axis, x, periodic=False):
    """Lower index and weight of linear interpolation on `axis` (clamped, or periodic)."""
    if periodic:
        n = axis.size
        u = np.mod(x - axis[0], 2 * np.pi) / (2 * np.pi) * n
        i = np.floor(u).astype(int) % n
        return i, (i + 1) % n, u - np.floor(u)
    xc = np.clip(x, axis[0], axis[-1])
    i = np.clip(np.searchsorted(axis, xc) - 1, 0, axis.size - 2)
    return i, i + 1, (xc - axis[i]) / (axis[i + 1] - axis[i])


class SecondHarmonicFunction:
    """Interpolated two-harmonic describing function of one cell.

    Parameters
    ----------
    ds : xarray.Dataset
        A ``describing_function_2h`` map.
    """

    def __init__(self, ds):
        _validate(ds, "two-harmonic describing function")
        self.mass_kg = float(ds.attrs["particle_mass_per_cell_kg"])
        self._axes = (np.log(ds["accel"].values), np.log(ds["frequency"].values), ds["ratio"].values,
                      ds["phase"].values)
        d1 = ds["mass_ratio"].values - 1j * ds["damping_ratio"].values
        self._d1_change = d1 - d1[:, :, :1, :1]
        self._nu = ds["nu_real"].values + 1j * ds["nu_imag"].values
        self.max_ratio = float(ds["ratio"].values[-1])

    def __call__(self, accel_g, frequency_hz, z):
        """``d1(|a1|, f, z) - d1(|a1|, f, 0)`` and ``nu(|a1|, f, z)``.

        Parameters
        ----------
        accel_g, frequency_hz : array_like
            ``|a1|`` (g) and the fundamental frequency (Hz), broadcast together with `z`.
        z : array_like
            Complex ``(a2 / a1^2) |a1|``.

        Returns
        -------
        d1_change, nu : numpy.ndarray
            Complex, dimensionless, of the broadcast shape.
        """
        la, lf, z = np.broadcast_arrays(np.log(np.maximum(np.asarray(accel_g, float), 1e-300)),
                                        np.log(np.asarray(frequency_hz, float)), np.asarray(z, complex))
        ws = [_weights(self._axes[0], la), _weights(self._axes[1], lf), _weights(self._axes[2], np.abs(z)),
              _weights(self._axes[3], np.angle(z), periodic=True)]
        d1 = np.zeros(la.shape, complex)
        nu = np.zeros(la.shape, complex)
        for corner in range(16):
            idx, wt = [], 1.0
            for k, (i0, i1, t) in enumerate(ws):
                hi = (corner >> k) & 1
                idx.append(i1 if hi else i0)
                wt = wt * (t if hi else 1.0 - t)
            d1 += wt * self._d1_change[tuple(idx)]
            nu += wt * self._nu[tuple(idx)]
        return d1, nu


__all__ = [
    "ASSUMPTIONS", "DEFAULT_GRID", "SecondHarmonicFunction", "SecondHarmonicGrid", "build_map",
    "harmonics_of_force", "load_map", "map_filename_2h", "read_map", "wall_motion", "write_map",
]
