"""Where the DEM integrator breaks: single-sphere restitution error against the time step.

One acrylic sphere (Table 2) hits the aluminium bottom face of a cell at speed v with no
gravity; the Tsuji-Hertz law with eq 15's damping gives exactly the pair's restitution
e at every speed (tests/dem/particles/test_particles_contact.py), so ``e_numerical / e - 1`` is
the integrator's error.  Eight start phases (the contact starting at different points
of a step) give the worst case.  The step is swept in multiples of the limit the engine
enforces (:func:`hcdamp.dem.particles.engine.time_step_limit`, a tenth of the contact time at
the declared impact speed); above it the engine refuses unless ``allow_unstable_dt``,
which this study sets.  The limit is tested against this map
(tests/validation/studies/test_studies_stability.py).
"""

import time
import warnings

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from hcdamp.data.errors import InputError
from hcdamp.dem.particles.cell import CellGeometry
from hcdamp.dem.particles.engine import CellEnsemble, default_contact, time_step_limit

#: Worst-phase restitution error the engine's step limit must keep (map: 2.2% at the limit, 4.2% at 1.5x).
RESTITUTION_TOLERANCE = 0.025
PHASES = 8


def wall_restitution(speed, dt, contact=None, phases=PHASES):
    """Numerical restitution of one sphere hitting the cell's bottom face, per start phase.

    Parameters
    ----------
    speed : float
        Normal impact speed, m/s.
    dt : float
        Time step, s (not checked against the limit).
    contact : dem.particles.contact.ContactModel, optional
        Default :func:`hcdamp.dem.particles.engine.default_contact`.
    phases : int

    Returns
    -------
    numpy.ndarray
        (phases,) outgoing / incoming normal speed.
    """
    contact = default_contact() if contact is None else contact
    half_h = CellGeometry().height_m / 2
    pos = np.zeros((phases, 1, 3))
    pos[:, 0, 2] = -half_h + contact.radius + speed * dt * (5 + np.arange(phases) / phases)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ens = CellEnsemble(1, phases, contact=contact, dt=dt, impact_speed=speed, gravity=0.0, positions=pos,
                           allow_unstable_dt=True)
    ens.set_velocities(np.tile([0.0, 0.0, -speed], (phases, 1, 1)))
    ens.run_prescribed(np.zeros((6 + int(3 * contact.shortest_contact_time(speed) / dt), 6)))
    return ens.velocities()[:, 0, 2] / speed


def restitution_map(dt_factors=(0.1, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0), speeds=(0.1, 1.0), progress=None):
    """Restitution error of the wall impact over dt / limit at each impact speed.

    Parameters
    ----------
    dt_factors : sequence of float
        Time steps as multiples of :func:`~hcdamp.dem.particles.engine.time_step_limit` at the speed.
    speeds : sequence of float
        Impact speeds, m/s.
    progress : callable, optional

    Returns
    -------
    xarray.Dataset
        Over (speed, dt_factor): ``dt`` (s), ``error`` (worst phase |e_num/e - 1|),
        ``mean_error`` (signed, phase mean), ``refused`` (bool: the engine refuses this
        step without ``allow_unstable_dt``); over speed ``limit`` (s) and
        ``contact_time`` (s); attrs ``restitution``, ``tolerance`` (:data:`RESTITUTION_TOLERANCE`),
        ``cpu_s``.
    """
    if not (len(dt_factors) and len(speeds) and min(dt_factors) > 0 and min(speeds) > 0):
        raise InputError("the time-step map needs positive dt factors and impact speeds")
    step = progress or (lambda label: None)
    t0 = time.process_time()
    contact = default_contact()
    e = contact.pw.restitution
    factors = np.asarray(dt_factors, float)
    err = np.full((len(speeds), factors.size), np.nan)
    mean = np.full_like(err, np.nan)
    refused = np.zeros(err.shape, bool)
    limits = np.array([time_step_limit(contact, v) for v in speeds])
    for i, v in enumerate(speeds):
        step(f"impact at {v:g} m/s")
        for j, a in enumerate(factors):
            r = wall_restitution(v, a * limits[i], contact) / e - 1
            err[i, j], mean[i, j] = np.abs(r).max(), r.mean()
            refused[i, j] = engine_refuses(a * limits[i], v, contact)
    dims = ("speed", "dt_factor")
    return xr.Dataset(
        {"dt": (dims, factors[None, :] * limits[:, None], {"units": "s"}),
         "error": (dims, err, {"units": "1", "long_name": "worst-phase |e_numerical / e - 1|"}),
         "mean_error": (dims, mean, {"units": "1"}),
         "refused": (dims, refused),
         "limit": ("speed", limits, {"units": "s"}),
         "contact_time": ("speed", [contact.shortest_contact_time(v) for v in speeds], {"units": "s"})},
        coords={"speed": ("speed", list(speeds), {"units": "m/s"}), "dt_factor": factors},
        attrs={"restitution": e, "tolerance": RESTITUTION_TOLERANCE, "phases": PHASES,
               "cpu_s": time.process_time() - t0},
    )


def engine_refuses(dt, speed, contact):
    """True if :class:`~hcdamp.dem.particles.engine.CellEnsemble` refuses `dt` at impact speed `speed`."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            CellEnsemble(1, 1, contact=contact, dt=float(dt), impact_speed=speed, gravity=0.0)
    except InputError:
        return True
    return False


def restitution_figure(ds):
    """Worst-phase restitution error vs dt per speed; the engine's limit and the breakdown level marked."""
    fig = Figure(figsize=(7.0, 4.6), layout="constrained")
    ax = fig.subplots()
    for i, v in enumerate(ds["speed"].values):
        dt, e, r = ds["dt"].values[i] * 1e6, ds["error"].values[i] * 100, ds["refused"].values[i]
        ax.plot(dt, e, "-", color=f"C{i}", label=f"{v:g} m/s")
        ax.scatter(dt[~r], e[~r], color=f"C{i}", s=28)
        ax.scatter(dt[r], e[r], facecolors="none", edgecolors=f"C{i}", s=40)
        ax.axvline(ds["limit"].values[i] * 1e6, color=f"C{i}", ls=":", lw=1,
                   label=f"engine limit at {v:g} m/s ({ds['limit'].values[i] * 1e6:.2g} us)")
    ax.axhline(100 * ds.attrs["tolerance"], color="grey", ls="--", lw=1, label=f"{ds.attrs['tolerance']:.1%} error")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time step (us)")
    ax.set_ylabel("worst-phase restitution error (%)")
    ax.set_title(f"DEM wall impact, e = {ds.attrs['restitution']:g} (hollow = refused by the engine)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return fig
