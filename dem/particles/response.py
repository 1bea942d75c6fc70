"""Cells under prescribed harmonic vertical motion: dissipated power and describing function.

The cell walls move as w = A sin(omega t), A = a / omega^2 for a peak acceleration a.
After settling and a warm-up, every cycle of every cell gives one sample of the
dissipated power; cycle-to-cycle scatter is about 100 % of the mean, so the confidence
interval comes from batch means over (cell, block of cycles) units.  The first harmonic
of the wall force F_z (force of the particles on the walls) gives the describing
function F_z1 = -m_eq a(t) - c_eq v(t): equivalent mass (kg) and damping (N s/m).
"""

import math
import time
import warnings

import numba
import numpy as np
import xarray as xr
from scipy import stats
from tqdm import tqdm

from hcdamp.data.errors import InputError
from hcdamp.data.memory import check_memory
from hcdamp.dem.particles.engine import CellEnsemble, check_time_step, default_contact, ensemble_bytes
from hcdamp.dem.particles.packing import particles_for_fill

__all__ = ["cell_response", "settled_ensemble"]

G0 = 9.81
_SETTLED = {}  # in-memory cache of settled ensembles


def settled_ensemble(n_particles, cells, contact, geometry=None, dt=1e-6, impact_speed=0.1, seed=0,
                     allow_unstable_dt=False):
    """A settled :class:`CellEnsemble`, cached in memory per parameter set (a fresh copy).

    Settling a 36-sphere cell takes about 20 ms of simulated time; the surrogate calls
    :func:`cell_response` on a grid of frequencies and amplitudes with the same packing.
    """
    key = (n_particles, cells, contact, geometry, dt, seed)
    if key not in _SETTLED:
        ens = CellEnsemble(n_particles, cells, contact=contact, geometry=geometry, dt=dt, impact_speed=impact_speed,
                           seed=seed, allow_unstable_dt=allow_unstable_dt)
        ens.settle()
        _SETTLED[key] = ens
    else:  # re-check the time step against this run's impact speed
        check_time_step(dt, contact, impact_speed, allow_unstable_dt)
    return _SETTLED[key].copy()


def response_bytes(n_particles, cells, frequency_hz, duration_s, warmup_cycles):
    """Peak bytes of :func:`cell_response`: two ensembles (settled cache + copy) and the per-cycle records.

    Each recorded cycle keeps seven per-cell energies (lists of small arrays, then stacked,
    then differenced: about 20 doubles per cell and cycle with the array overheads).

    Returns
    -------
    float
        Bytes.
    """
    records = max(1.0, round(duration_s * frequency_hz)) + 1
    per_record = 7 * (8 * float(cells) + 120) + 12 * 8 * float(cells)
    bounds = 16 * (records + max(warmup_cycles, 0))
    return 2 * ensemble_bytes(n_particles, cells) + records * per_record + bounds


def _check_size(n, cells, frequency_hz, duration_s, warmup_cycles, dt):
    """Refuse, before allocating, a run larger than the machine's memory (the message says its size)."""
    steps = (max(warmup_cycles, 0) / frequency_hz + duration_s) / dt if dt > 0 else math.nan  # dt checked later
    check_memory(response_bytes(n, cells, frequency_hz, duration_s, warmup_cycles),
                 f"cell DEM of {cells:.3g} cells x {n} particles over {steps:.3g} time steps "
                 f"({steps * cells * n:.2g} particle-steps)")


def _positive(name, value):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a positive finite number, got {value!r}")


def _interval(samples, level=0.95):
    """Mean and t-interval of independent samples (NaN bounds for fewer than 2)."""
    mean = float(np.mean(samples))
    if samples.size < 2:
        return mean, (math.nan, math.nan)
    half = stats.t.ppf(0.5 + level / 2, samples.size - 1) * np.std(samples, ddof=1) / math.sqrt(samples.size)
    return mean, (mean - half, mean + half)


def cell_response(fill, frequency_hz, accel_g, duration_s=1.0, cells=8, contact="mindlin", dt=1e-6,
                  warmup_cycles=5, geometry=None, model=None, seed=0, progress=False, allow_unstable_dt=False,
                  n_particles=None):
    """Mean dissipated power and describing function of cells under harmonic motion.

    Parameters
    ----------
    fill : float
        Nominal fill fraction in (0, 1]: N = round(36 F) spheres per cell.
    frequency_hz, accel_g : float
        Frequency (Hz) and peak acceleration (g = 9.81 m/s^2) of the wall motion.
    duration_s : float
        Measured vibration time (s) per cell, after `warmup_cycles` cycles.
    cells : int
        Independent cells (different random packings).
    contact : {"mindlin", "coulomb"}
        Tangential model, used with Table 2's materials unless `model` is given.
    dt : float
        Time step (s).
    warmup_cycles : int
        Cycles run before measuring (the bed's start-up transient).
    geometry : CellGeometry, optional
    model : ContactModel, optional
        Full contact description (overrides `contact`).
    seed : int
        Packing seed.
    progress : bool
        Show a tqdm bar on stderr.
    allow_unstable_dt : bool
        Warn instead of refusing a time step above the stable limit.
    n_particles : int, optional
        Spheres per cell instead of round(36 F).

    Returns
    -------
    xarray.Dataset
        Scalars ``power_w`` (mean power lost by the walls, i.e. by the structure, over cells
        and cycles; equals 1/2 c_eq (A omega)^2), ``power_ci_w`` (bound: lo, hi; 95 %
        t-interval over batch means), ``power_dissipated_w`` (normal damping + friction;
        differs from ``power_w`` by the bed's energy change, e.g. compaction, and the
        discretisation error, see ``energy_balance_error``), ``power_normal_damping_w``,
        ``power_friction_w``, ``power_particle_particle_w``, ``power_particle_wall_w``,
        ``equivalent_mass_kg``, ``equivalent_damping_n_s_per_m``,
        ``energy_balance_error`` (|W - D - dE| / W), ``particle_steps_per_s``,
        ``max_overlap_ratio``; arrays ``cycle_power_w(cell, cycle)``; attrs with the counts
        (cells, cycles, ci_samples, particles_per_cell, ...).
    """
    n = particles_for_fill(fill) if n_particles is None else n_particles
    for name, value in (("frequency", frequency_hz), ("acceleration", accel_g), ("duration", duration_s)):
        _positive(name, value)
    if not (isinstance(cells, (int, np.integer)) and cells >= 1):
        raise InputError(f"number of cells must be a positive integer, got {cells!r}")
    _check_size(n, cells, frequency_hz, duration_s, warmup_cycles, dt)
    model = default_contact(contact) if model is None else model
    omega = 2 * math.pi * frequency_hz
    accel = accel_g * G0
    amp = accel / omega**2
    period = 1.0 / frequency_hz
    impact = 2.0 * accel / omega  # relative impact speed ~ twice the peak wall speed
    ens = settled_ensemble(n, cells, model, geometry, dt, impact, seed, allow_unstable_dt)
    ncycles = max(1, int(round(duration_s / period)))
    bounds = np.round(np.arange(warmup_cycles + ncycles + 1) * period / dt).astype(np.int64)

    rec = {k: [] for k in ("wall", "damp_pp", "damp_pw", "tan_pp", "tan_pw", "stored")}
    proj = np.zeros((cells, 3))

    def record():
        acc = ens.accumulated()
        e = ens.stored_energy()
        rec["wall"].append(acc.wall_work.values)
        rec["damp_pp"].append(acc.damping_pp.values)
        rec["damp_pw"].append(acc.damping_pw.values)
        rec["tan_pp"].append(acc.tangential_pp.values)
        rec["tan_pw"].append(acc.tangential_pw.values)
        rec["stored"].append(np.stack([e.kinetic + e.rotational + e.potential + e.elastic_normal,
                                       e.elastic_tangential.values]))

    busy = 0.0
    bar = tqdm(total=warmup_cycles + ncycles, disable=not progress, unit="cycle", desc="cell DEM", leave=False)
    for k in range(warmup_cycles + ncycles):
        if k == warmup_cycles:
            record()
            proj[:] = 0.0
        t0 = time.perf_counter()
        ens.run_harmonic(amp, omega, int(bounds[k + 1] - bounds[k]), proj)
        busy += time.perf_counter() - t0 if k >= warmup_cycles else 0.0
        ens.check_health()
        if k >= warmup_cycles:
            record()
        bar.update()
    bar.close()

    wall, damp_pp, damp_pw, tan_pp, tan_pw, stored = (
        np.array(rec[k]) for k in ("wall", "damp_pp", "damp_pw", "tan_pp", "tan_pw", "stored"))
    mech, elt = stored[:, 0], stored[:, 1]  # (record, cell)
    friction = np.diff(tan_pp + tan_pw, axis=0) - np.diff(elt, axis=0)
    normal = np.diff(damp_pp + damp_pw, axis=0)
    cycle_power = (np.diff(wall, axis=0) / period).T  # (cell, cycle): what the walls lose
    window = ncycles * period
    dissipated = normal.sum(0) + friction.sum(0)
    work = wall[-1] - wall[0]
    balance = np.abs(work - dissipated - (mech[-1] - mech[0] + elt[-1] - elt[0])).sum() / max(np.abs(work).sum(),
                                                                                           1e-300)

    # batch means: >= 20 units over cells x blocks of cycles when there are enough cycles
    blocks = max(1, min(ncycles, math.ceil(20 / cells)))
    units = np.concatenate([b.mean(axis=1) for b in np.array_split(cycle_power, blocks, axis=1)])
    power, ci = _interval(units)

    window_steps = int(bounds[-1] - bounds[warmup_cycles])
    f_sin = 2 * proj[:, 0] / (window_steps * dt)
    f_cos = 2 * proj[:, 1] / (window_steps * dt)
    m_eq = f_sin / (amp * omega**2)
    c_eq = -f_cos / (amp * omega)
    pp_power = float((damp_pp[-1] - damp_pp[0] + tan_pp[-1] - tan_pp[0]).mean()) / window
    steps_per_s = ens.particle_steps * window_steps / busy

    cell = np.arange(cells)
    scalar = lambda v, units, desc: ((), float(v), {"units": units, "long_name": desc})  # noqa: E731
    ds = xr.Dataset(
        {
            "power_w": scalar(power, "W", "mean power the walls lose to the particles, per cell"),
            "power_ci_w": (("bound",), np.array(ci), {"units": "W", "long_name": "95% confidence interval"}),
            "power_dissipated_w": scalar(dissipated.mean() / window, "W",
                                         "normal damping + friction dissipation per cell"),
            "power_normal_damping_w": scalar(normal.sum(0).mean() / window, "W", "normal damping"),
            "power_friction_w": scalar(friction.sum(0).mean() / window, "W", "tangential (friction) dissipation"),
            "power_particle_particle_w": scalar(pp_power, "W", "dissipated in particle-particle contacts"),
            "power_particle_wall_w": scalar(dissipated.mean() / window - pp_power, "W",
                                            "dissipated in particle-wall contacts"),
            "equivalent_mass_kg": scalar(m_eq.mean(), "kg", "first-harmonic in-phase wall force / acceleration"),
            "equivalent_damping_n_s_per_m": scalar(c_eq.mean(), "N s/m", "first-harmonic quadrature force / velocity"),
            "energy_balance_error": scalar(balance, "1", "|W - D - dE| / |W| over the window"),
            "particle_steps_per_s": scalar(steps_per_s, "1/s", "particle-steps per second of wall time"),
            "max_overlap_ratio": scalar(ens.accumulated().max_overlap_ratio.max(), "1", "largest overlap / radius"),
            "cycle_power_w": (("cell", "cycle"), cycle_power, {"units": "W"}),
            "cell_equivalent_mass_kg": (("cell",), m_eq, {"units": "kg"}),
            "cell_equivalent_damping_n_s_per_m": (("cell",), c_eq, {"units": "N s/m"}),
        },
        coords={"cell": cell, "cycle": np.arange(ncycles), "bound": ["lo", "hi"]},
        attrs={
            "particles_per_cell": int(n), "particle_mass_kg": float(n * model.mass), "cells": int(cells),
            "cycles": int(ncycles), "ci_samples": int(units.size), "warmup_s": warmup_cycles * period,
            "duration_s": window, "dt_s": dt, "contact": model.tangential, "frequency_hz": frequency_hz,
            "accel_g": accel_g, "amplitude_m": amp, "threads": numba.get_num_threads(),
            "method": "prescribed harmonic wall motion w = A sin(2 pi f t), after settling and warm-up",
        },
    )
    if units.size < 2:
        warnings.warn("one cell and one cycle give no confidence interval: use more cells or cycles",
                      RuntimeWarning, stacklevel=2)
    return ds
