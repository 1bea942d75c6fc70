"""Python API of the cell DEM: an ensemble of independent cells advanced together.

:class:`CellEnsemble` owns the state arrays of :mod:`hcdamp.dem.particles.kernels` (layout
documented there) and wraps the kernels: deposition and settling, stepping under given
wall kinematics, harmonic and prescribed motion, energies.  Every cell holds spheres of
one material; cells never interact.
"""

import math
import warnings

import numpy as np
import xarray as xr

from hcdamp.data import load_contact_pair, load_materials
from hcdamp.data.errors import InputError
from hcdamp.dem.particles import kernels as K
from hcdamp.dem.particles.cell import CellGeometry
from hcdamp.dem.particles.contact import ContactModel
from hcdamp.dem.particles.materials import rayleigh_time
from hcdamp.dem.particles.packing import deposit
from hcdamp.dem.particles.runin import check_run_in

__all__ = ["CellEnsemble", "default_contact", "time_step_limit", "check_time_step"]

# an overlap beyond this fraction of the radius means the time step or the speeds are
# outside what the contact law resolves (a 5 m/s wall impact gives 0.8 %)
OVERLAP_WARN = 0.02
OVERLAP_FAIL = 0.2
MIN_IMPACT_SPEED = 0.05  # m/s, floor of the impact-speed estimate (settling, low g)


def default_contact(tangential="mindlin", **overrides):
    """Table 2's acrylic spheres in aluminium cells with `tangential` friction model.

    ``overrides`` replace :class:`~hcdamp.dem.particles.contact.ContactModel` fields.
    """
    mats = load_materials()
    fields = dict(
        particle=mats["acrylic"],
        wall=mats["aluminium"],
        pp=load_contact_pair("acrylic", "acrylic"),
        pw=load_contact_pair("acrylic", "aluminium"),
        tangential=tangential,
    )
    fields.update(overrides)
    return ContactModel(**fields)


def time_step_limit(contact, impact_speed):
    """Largest accepted time step (s): a tenth of the shortest contact at `impact_speed` (m/s)."""
    return contact.shortest_contact_time(max(impact_speed, MIN_IMPACT_SPEED)) / 10.0


def check_time_step(dt, contact, impact_speed, allow_unstable=False):
    """Refuse (InputError) `dt` above :func:`time_step_limit`; warn above 0.3 Rayleigh times.

    With ``allow_unstable`` (studies of where the integrator breaks) the refusal becomes
    a warning.
    """
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"time step must be a positive number of seconds, got {dt!r}")
    limit = time_step_limit(contact, impact_speed)
    if dt > limit:
        msg = (f"time step {dt * 1e6:g} us exceeds the stable limit {limit * 1e6:.3g} us "
               f"(a tenth of the contact time at impact speed {max(impact_speed, MIN_IMPACT_SPEED):.3g} m/s)")
        if not allow_unstable:
            raise InputError(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=3)
    t_r = rayleigh_time(contact.particle, contact.radius)
    if limit >= dt > 0.3 * t_r:
        warnings.warn(f"time step {dt * 1e6:g} us is above 0.3 Rayleigh times ({0.3 * t_r * 1e6:.3g} us)",
                      RuntimeWarning, stacklevel=3)


def ensemble_bytes(n_particles, cells):
    """Bytes of the state arrays of a :class:`CellEnsemble` (the allocations of its constructor).

    Parameters
    ----------
    n_particles : int
        Spheres per cell (the largest, if they differ).
    cells : int
        Cells of the ensemble.

    Returns
    -------
    float
        Bytes (float: a user's cell count may exceed any integer array's size).
    """
    n, c = float(n_particles), float(cells)
    npair = max(n * (n - 1) / 2, 1.0)
    per_cell = 8 * (K.NF * n + 4 * npair + 4 * K.NWALL * n + K.NIP + K.NCP + K.NE + 6 + 3) + 4 * 3 * npair
    return c * per_cell


class CellEnsemble:
    """Independent honeycomb cells of spheres, advanced together by the numba kernels.

    Parameters
    ----------
    n_particles : int or array_like of int
        Spheres per cell (one value, or one per cell).
    cells : int
        Number of cells (ignored when `n_particles` is an array).
    contact : ContactModel, optional
        Materials and contact law; :func:`default_contact` by default.
    geometry : CellGeometry, optional
    dt : float
        Time step (s), checked with :func:`check_time_step` against `impact_speed`.
    impact_speed : float
        Largest expected normal impact speed (m/s) for the time-step check.
    gravity : float
        Gravitational acceleration (m/s^2) along -Z.
    skin : float, optional
        Neighbour-list skin (m); 0.1 r by default.
    seed : int
        Seed of the random deposition (cell c uses ``(seed, c)``).
    positions : array_like, optional
        (cells, n, 3) initial positions in metres instead of a deposition.
    allow_unstable_dt : bool
        Turn the time-step refusal into a warning (stability studies only).
    """

    def __init__(self, n_particles, cells=1, contact=None, geometry=None, dt=1e-6, impact_speed=0.1,
                 gravity=9.81, skin=None, seed=0, positions=None, allow_unstable_dt=False):
        contact = default_contact() if contact is None else contact
        geometry = CellGeometry() if geometry is None else geometry
        counts = np.atleast_1d(np.asarray(n_particles))
        if counts.size == 1:
            if not (isinstance(cells, (int, np.integer)) and cells >= 1):
                raise InputError(f"number of cells must be a positive integer, got {cells!r}")
            counts = np.full(int(cells), counts[0])
        if not (np.issubdtype(counts.dtype, np.integer) and (counts >= 1).all()):
            raise InputError(f"particles per cell must be positive integers, got {n_particles!r}")
        if not (math.isfinite(gravity) and gravity >= 0):
            raise InputError(f"gravity must be >= 0, got {gravity}")
        check_time_step(dt, contact, impact_speed, allow_unstable_dt)
        geometry.check_fits(contact.radius)
        self.contact, self.geometry, self.dt, self.gravity = contact, geometry, float(dt), float(gravity)
        self.step_count = 0
        ncell, npmax = counts.size, int(counts.max())
        npair = max(npmax * (npmax - 1) // 2, 1)
        self.ps = np.zeros((ncell, K.NF, npmax))
        self.hist_pp = np.zeros((ncell, npair, 4))
        self.hist_pw = np.zeros((ncell, npmax * K.NWALL, 4))
        self.nl = np.zeros((ncell, npair, 3), dtype=np.int32)
        self.ip = np.zeros((ncell, K.NIP), dtype=np.int64)
        self.cp = np.zeros((ncell, K.NCP))
        self.en = np.zeros((ncell, K.NE))
        self.kin = np.zeros((ncell, 6))
        self.reaction = np.zeros((ncell, 3))
        self.ip[:, K.NP] = counts
        self.ip[:, K.MODEL] = K.MINDLIN if contact.tangential == "mindlin" else K.COULOMB
        self.cp[:] = self._parameters(skin)
        if positions is None:
            for c, n in enumerate(counts):
                pos = deposit(int(n), geometry, contact.radius, np.random.default_rng((seed, c)))
                self.ps[c, K.X:K.Z + 1, :n] = pos.T
        else:
            pos = np.asarray(positions, dtype=float)
            if pos.shape != (ncell, npmax, 3) or not np.isfinite(pos).all():
                raise InputError(f"positions must be a finite ({ncell}, {npmax}, 3) array, got shape {pos.shape}")
            self.ps[:, K.X:K.Z + 1, :] = pos.transpose(0, 2, 1)
        K.init_cells(*self.arrays())

    def _parameters(self, skin):
        ct = self.contact
        pp, pw = ct.coefficients("pp"), ct.coefficients("pw")
        row = np.zeros(K.NCP)
        row[K.RAD] = ct.radius
        row[K.MASS] = ct.mass
        row[K.INVM] = 1.0 / ct.mass
        row[K.INVI] = 1.0 / (0.4 * ct.mass * ct.radius**2)
        row[K.HHEX] = self.geometry.inradius
        row[K.HZ] = self.geometry.half_height
        row[K.GRAV] = self.gravity
        row[K.SKIN] = 0.1 * ct.radius if skin is None else skin
        if not row[K.SKIN] > 0:
            raise InputError(f"neighbour-list skin must be positive, got {skin}")
        for suffix, co in (("PP", pp), ("PW", pw)):
            for key in ("kn", "cn", "kt", "ct", "mu", "mt"):
                row[getattr(K, f"{key.upper()}_{suffix}")] = co[key]
        row[K.VREG] = ct.v_reg
        return row

    # -- state ------------------------------------------------------------------
    @property
    def cells(self):
        """Number of cells."""
        return self.ps.shape[0]

    @property
    def counts(self):
        """Particles per cell (int array)."""
        return self.ip[:, K.NP].copy()

    @property
    def particle_steps(self):
        """Particle-steps per step (total spheres)."""
        return int(self.ip[:, K.NP].sum())

    def arrays(self):
        """The kernel argument tuple (ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction)."""
        return (self.ps, self.hist_pp, self.hist_pw, self.nl, self.ip, self.cp, self.en, self.kin,
                self.reaction)

    def positions(self):
        """Particle centres (cell, particle, xyz) in metres, inertial frame (NaN padded)."""
        pos = self.ps[:, K.X:K.Z + 1, :].transpose(0, 2, 1).copy()
        for c, n in enumerate(self.counts):
            pos[c, n:] = np.nan
        return pos

    def velocities(self):
        """Particle velocities (cell, particle, xyz) in m/s (NaN padded)."""
        vel = self.ps[:, K.VX:K.VZ + 1, :].transpose(0, 2, 1).copy()
        for c, n in enumerate(self.counts):
            vel[c, n:] = np.nan
        return vel

    def set_velocities(self, velocities, angular=None):
        """Set particle velocities (m/s) and angular velocities (rad/s), (cell, particle, 3)."""
        self.ps[:, K.VX:K.VZ + 1, :] = np.asarray(velocities, dtype=float).transpose(0, 2, 1)
        if angular is not None:
            self.ps[:, K.WX:K.WZ + 1, :] = np.asarray(angular, dtype=float).transpose(0, 2, 1)

    def stored_energy(self):
        """Per-cell energies (J) of the current state as a Dataset over ``cell``.

        ``kinetic``, ``rotational``, ``potential`` (m g z, inertial z), ``elastic_normal``
        and ``elastic_tangential`` (Mindlin springs).
        """
        out = np.zeros((self.cells, K.NS))
        K.stored_energy(self.ps, self.hist_pp, self.hist_pw, self.nl, self.ip, self.cp, self.kin, out)
        names = ("kinetic", "rotational", "potential", "elastic_normal", "elastic_tangential")
        return xr.Dataset({n: ("cell", out[:, k], {"units": "J"}) for k, n in enumerate(names)})

    def accumulated(self):
        """Per-cell energy accumulators (J) since the start, as a Dataset over ``cell``.

        ``wall_work`` done by the walls on the particles, ``damping_pp``/``damping_pw``
        normal-damping dissipation, ``tangential_pp``/``tangential_pw`` energy absorbed
        by tangential forces (friction dissipation + stored tangential spring energy).
        """
        e = self.en
        data = dict(wall_work=e[:, K.E_WALL], damping_pp=e[:, K.E_DAMP_PP], damping_pw=e[:, K.E_DAMP_PW],
                    tangential_pp=e[:, K.E_TAN_PP], tangential_pw=e[:, K.E_TAN_PW])
        ds = xr.Dataset({k: ("cell", v.copy(), {"units": "J"}) for k, v in data.items()})
        ds["max_overlap_ratio"] = ("cell", e[:, K.E_MAXOVERLAP] / self.contact.radius)
        return ds

    def check_health(self):
        """Raise FloatingPointError on non-finite state or overlaps > 20 % of r; warn above 2 %."""
        if not np.isfinite(self.ps).all():
            raise FloatingPointError("DEM state became non-finite: the time step is unstable")
        ratio = self.en[:, K.E_MAXOVERLAP].max() / self.contact.radius
        if ratio > OVERLAP_FAIL:
            raise FloatingPointError(
                f"particle overlap reached {ratio:.1%} of the radius: the time step is unstable")
        if ratio > OVERLAP_WARN:
            warnings.warn(f"particle overlap reached {ratio:.1%} of the radius: reduce the time step",
                          RuntimeWarning, stacklevel=2)

    # -- stepping ---------------------------------------------------------------
    def step(self, kin):
        """One step under wall kinematics `kin` (cells, 6); returns the reaction (cells, 3).

        Reaction columns: Fz on the walls (N), Mx, My about the cell centre (N m).
        """
        kin = np.asarray(kin, dtype=float)
        if kin.shape != self.kin.shape or not np.isfinite(kin).all():
            raise InputError(f"wall kinematics must be a finite {self.kin.shape} array")
        self.kin[:] = kin
        K.step_cells(*self.arrays()[:-2], self.kin, self.dt, self.reaction)
        self.step_count += 1
        return self.reaction.copy()

    def run_harmonic(self, amplitude, omega, nsteps, proj=None):
        """Advance `nsteps` under w = amplitude sin(omega t) (m, rad/s); t counts from step 0.

        Returns ``proj`` (cells, 3): integrals of Fz sin, Fz cos and Fz over these steps (N s).
        """
        if not (math.isfinite(amplitude) and math.isfinite(omega)):
            raise InputError("harmonic motion amplitude and frequency must be finite")
        proj = np.zeros((self.cells, 3)) if proj is None else proj
        K.run_harmonic(*self.arrays(), float(amplitude), float(omega), self.step_count, int(nsteps),
                       self.dt, proj)
        self.step_count += int(nsteps)
        return proj

    def run_prescribed(self, kin_series):
        """Advance through `kin_series` (nsteps, 6), the same wall motion for every cell.

        Returns the reactions (nsteps, cells, 3).
        """
        series = np.ascontiguousarray(kin_series, dtype=float)
        if series.ndim != 2 or series.shape[1] != 6 or not np.isfinite(series).all():
            raise InputError("prescribed motion must be a finite (nsteps, 6) array of "
                             "w, dw/dx, dw/dy and their rates")
        out = np.zeros((series.shape[0], self.cells, 3))
        K.run_prescribed(*self.arrays(), series, self.dt, out)
        self.step_count += series.shape[0]
        return out

    def settle(self, max_time=0.3, chunk=0.005, kinetic_tol=1e-5):
        """Let the spheres come to rest under gravity, the walls held where they are.

        Runs chunks of `chunk` seconds until the mean kinetic energy per sphere is below
        `kinetic_tol` m g r in every cell at two chunk ends in a row, or `max_time` (s) has
        passed (36 spheres: about 80 ms; the wall force is then the weight within 1e-3).  The step counter
        is reset, so a following harmonic run starts at t = 0.

        Returns
        -------
        float
            Settling time used (s).
        """
        ct = self.contact
        ref = kinetic_tol * ct.mass * max(self.gravity, 1.0) * ct.radius
        steps = max(1, int(round(chunk / self.dt)))
        elapsed = 0.0
        quiet = 0
        self.kin[:, 3:] = 0.0
        while elapsed < max_time:
            K.run_steady(*self.arrays(), steps, self.dt)
            elapsed += steps * self.dt
            self.check_health()
            e = self.stored_energy()
            per = (e.kinetic + e.rotational).values / self.counts
            quiet = quiet + 1 if (per < ref).all() else 0
            if quiet == 2:
                break
        self.step_count = 0
        self.en[:] = 0.0
        return elapsed

    def run_in(self, accel_g, frequency_hz, cycles):
        """Shake the cells in: `cycles` cycles of a pure sine of peak `accel_g` (g) at
        `frequency_hz` (Hz), then :meth:`settle` again (the step counter restarts at 0).

        A poured and settled bed compacts under vibration, and its dissipation near
        lift-off falls with it over the first few hundred cycles; a run-in brings the bed
        to the state a test article's particles are in after its first sweeps
        (:mod:`hcdamp.dem.particles.runin`).
        """
        check_run_in(accel_g, frequency_hz, cycles)
        if cycles == 0:
            return
        w = 2.0 * math.pi * frequency_hz
        self.run_harmonic(accel_g * self.gravity / w**2, w, int(round(cycles / (frequency_hz * self.dt))))
        self.check_health()
        self.settle()

    def copy(self):
        """An independent copy of the ensemble (same state)."""
        new = object.__new__(CellEnsemble)
        new.__dict__.update(self.__dict__)
        for name in ("ps", "hist_pp", "hist_pw", "nl", "ip", "cp", "en", "kin", "reaction"):
            setattr(new, name, getattr(self, name).copy())
        return new

