"""Speed versus accuracy of the simulator's levels: damping error against CPU time.

The scene is the paper's centre patch (``data/scenes/paper_centre.toml``, Table 5's fill).
L0 (:func:`hcdamp.dem.coupling.lumped.simulate_l0`: rigidly attached particle mass, the
scene's modal damping) and L1 (:func:`hcdamp.dem.coupling.harmonic.solve_scene`: harmonic
balance with the shipped describing-function maps) over its knobs - representative
points per patch side and frequency step - give the four excited modes' damping; a
case's error is the mean relative damping error against Table 5's experiment at the
scene's fill, and against the finest L1 case (the knobs' own discretisation error).
The modal plate is built once outside the timing (both levels need it).

L2 (the coupled transient, :func:`l2_tradeoff`) is compared where a damping estimate is
affordable: mode (1,1) by a stepped sine across it (:func:`mode1_scene`), over N_rep, dt
and dwell, each run cached by scene (:func:`l2_case`).  L0, L1 and L2 are reduced by the
same one-mode fit (:func:`sdof_fit`) on the same lines, and the error is against the
most converged L2 run; there every level's CPU time includes its own modal plate.
"""

import json
import math
from pathlib import Path
import time
import warnings

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from scipy.optimize import least_squares

from hcdamp.data import load_damping_table
from hcdamp.data.atomic import atomic_path
from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.report.figures import mark_pareto, pareto_front


def _scene_damping(modes, labels):
    lab = [str(v) for v in modes["label"].values]
    return np.array([float(modes["damping_ratio"].values[lab.index(x)]) if x in lab else np.nan for x in labels])


def simulator_tradeoff(n_sides=(2, 3, 4), resolutions=(1.0, 0.5), repeats=3, l2="quick", cache_dir=None):
    """Damping error and CPU time of L0 and of L1 over (points per side, frequency step), and of L2.

    Parameters
    ----------
    n_sides : sequence of int
        L1 representative points per patch side.
    resolutions : sequence of float
        L1 frequency steps, Hz.
    repeats : int
        CPU time is the median of this many runs.
    l2 : str or sequence of (n_rep, dt_us, dwell_s) or None
        The L2 grid of :func:`l2_tradeoff` (a key of :data:`L2_GRIDS`); None leaves L2 out.
    cache_dir : path, optional
        L2 case cache (:func:`l2_case`).

    Returns
    -------
    xarray.Dataset
        Over ``case``: ``level`` ("L0"/"L1"), ``n_side``, ``resolution_hz``, ``cpu_s``,
        ``damping(case, mode)``, ``error_vs_exp`` and ``error_vs_reference`` (mean
        |relative error| over the modes), ``pareto`` (on error_vs_exp), ``pareto_reference`` (L1 cases, on
        error_vs_reference: the reference itself is on it by construction); ``exp(mode)``;
        attrs ``fill``, ``reference`` (the finest L1 case), ``mesh``; with `l2`, the ``run``
        variables of :func:`l2_tradeoff` (mode (1,1) by one stepped-sine fit for L0, L1 and L2).
    """
    from hcdamp.dem.coupling.harmonic import solve_scene
    from hcdamp.dem.coupling.lumped import simulate_l0
    from hcdamp.dem.coupling.modal import modal_plate
    from hcdamp.dem.coupling.scene import load_scene

    if not (len(n_sides) and len(resolutions)) or min(n_sides) < 1 or min(resolutions) <= 0:
        raise InputError("give at least one points-per-side >= 1 and one frequency step > 0 Hz")
    scene = load_scene()
    fill = float(scene.patches[0].fill)
    table = load_damping_table()
    labels = [str(v) for v in table["label"].values]
    exp = table["exp"].sel(fill_fraction=fill, method="nearest").values
    plate_modes = modal_plate(scene)

    def timed(fn):
        times, out = [], None
        for _ in range(repeats):
            t = time.process_time()
            out = fn()
            times.append(time.process_time() - t)
        return float(np.median(times)), out

    rows = []
    cpu, (modes0, _) = timed(lambda: simulate_l0(scene))
    rows.append(("L0", 0, np.nan, cpu, _scene_damping(modes0, labels)))
    for n in n_sides:
        for r in resolutions:
            cpu, (_, modes1) = timed(lambda: solve_scene(scene, n_side=int(n), resolution_hz=float(r),
                                                         plate_and_modes=plate_modes))
            rows.append(("L1", int(n), float(r), cpu, _scene_damping(modes1, labels)))
    level, n_side, res, cpu, z = (list(c) for c in zip(*rows))
    z = np.array(z)
    l1 = [i for i, lv in enumerate(level) if lv == "L1"]
    ref = max(l1, key=lambda i: (n_side[i], -res[i]))
    err_exp = np.nanmean(np.abs(z / exp - 1), axis=1)
    err_ref = np.nanmean(np.abs(z / z[ref] - 1), axis=1)
    front = np.zeros(len(rows), bool)
    front[pareto_front(cpu, err_exp)] = True
    front_ref = np.zeros(len(rows), bool)
    front_ref[np.asarray(l1)[pareto_front(np.asarray(cpu)[l1], err_ref[l1])]] = True
    ds = xr.Dataset(
        {"level": ("case", level), "n_side": ("case", n_side), "resolution_hz": ("case", res, {"units": "Hz"}),
         "cpu_s": ("case", cpu, {"units": "s"}), "damping": (("case", "mode"), z, {"units": "1"}),
         "error_vs_exp": ("case", err_exp, {"units": "1"}), "error_vs_reference": ("case", err_ref, {"units": "1"}),
         "pareto": ("case", front), "pareto_reference": ("case", front_ref),
         "exp": ("mode", exp, {"long_name": "Table 5 experiment"})},
        coords={"case": np.arange(len(rows)), "mode": np.arange(1, len(labels) + 1), "label": ("mode", labels)},
        attrs={"fill": fill, "mesh": str(scene.mesh), "reference": f"L1, {n_side[ref]}x{n_side[ref]} points, "
                                                                   f"{res[ref]:g} Hz", "repeats": repeats},
    )
    if l2 is None:
        return ds
    runs = l2_tradeoff(l2, n_sides=n_sides, cache_dir=cache_dir)
    return ds.assign(runs.data_vars).assign_attrs(runs.attrs)


# --- L2: the coupled transient's knobs, on mode (1,1) by stepped sine ------------------------------

#: Dwell lines across mode (1,1) of the 75% centre patch (BENCHMARKS.md, L1 surrogate 4b), Hz.
MODE1_LINES_HZ = (130.0, 145.0, 152.0, 158.0, 165.0, 175.0)
#: Lead-in dwells at the first line, discarded: the bed's first response from rest is the slowest to settle.
LEAD_IN_DWELLS = 1
#: Seconds the coupled plate + bed settle before the excitation starts.
L2_SETTLE_S = 0.02
#: Knob grids ``(n_rep, dt_us, dwell_s)``: ``quick`` for the test suite (seconds), ``full`` by hand
#: (about 20 CPU-min: ``tests/bench/bench_l2_tradeoff.py``): N_rep 1..32 at 1 us and 0.08 s, dt and
#: dwell one at a time around N_rep 16, and the reference, finest in every knob.  The nominal dt is
#: rounded down to ``1/(fs k)``; 2 us is refused by the scene's stability check (t_contact/10 =
#: 1.35 us at the ~1 m/s impacts it assumes), so 1.35 us is the coarse step.
L2_GRIDS = {
    "quick": ((1, 1.0, 0.08),),
    "full": tuple((n, 1.0, 0.08) for n in (1, 2, 4, 8, 16, 32))
    + ((16, 0.5, 0.08), (16, 1.35, 0.08), (16, 1.0, 0.04), (16, 1.0, 0.12), (32, 0.5, 0.12)),
}
#: A dwell whose 4th-quarter transmissibility differs from its 3rd by more than this is not steady (a few
#: cells' bed alone scatters by 5-8% between quarters of a 0.08 s dwell at mode (1,1)).
STEADY_TOLERANCE = 0.1


def first_harmonic(x, t, f):
    """Complex amplitude of the component of `x` at `f` Hz (least squares on cos, sin and a constant).

    The sine-dwell estimator's fit (:func:`hcdamp.ema.dwell.harmonic_fit`) on uniformly sampled times `t`.
    """
    from hcdamp.ema.dwell import harmonic_fit

    fs = (t.size - 1) / (t[-1] - t[0])
    return harmonic_fit(np.asarray(x, dtype=float)[None, :], fs, f, t[0] * fs, harmonics=1)[0][0, 0]


def stepped_transmissibility(rec, lines_hz, response="1Z", reference="base"):
    """First-harmonic transmissibility of a stepped-sine recording, one value per dwell.

    Each dwell's second half is fitted (the first half lets the switching transient decay);
    its third and fourth quarters are compared as a steady-state check.

    Parameters
    ----------
    rec : xarray.Dataset
        Recording schema (``accel(channel, time)``, attr ``fs``), dwells of equal length.
    lines_hz : sequence of float
        The dwell frequencies, in order, Hz.

    Returns
    -------
    T : numpy.ndarray
        Complex `response`/`reference` ratio per line.
    unsteady : numpy.ndarray
        ``|T(4th quarter)| / |T(3rd quarter)| - 1`` per line.

    Warns
    -----
    RuntimeWarning
        If a dwell is not steady within :data:`STEADY_TOLERANCE` (dwell too short for the damping).
    """
    fs = float(rec.attrs["fs"])
    x = rec.accel.sel(channel=response).values.astype(float)
    b = rec.accel.sel(channel=reference).values.astype(float)
    n = x.size // len(lines_hz)
    if min(lines_hz) * n / fs < 4:
        raise InputError(f"dwells of {n / fs:.3g} s hold fewer than 4 cycles of {min(lines_hz):g} Hz: too short to fit")
    t = np.arange(x.size) / fs
    T, unsteady = [], []
    for k, f in enumerate(lines_hz):
        def ratio(a, c, s=k * n):
            sl = slice(s + a, s + c)
            return first_harmonic(x[sl], t[sl], f) / first_harmonic(b[sl], t[sl], f)
        T.append(ratio(n // 2, n))
        unsteady.append(abs(ratio(3 * n // 4, n)) / abs(ratio(n // 2, 3 * n // 4)) - 1)
    unsteady = np.asarray(unsteady)
    if np.max(np.abs(unsteady)) > STEADY_TOLERANCE:
        k = int(np.argmax(np.abs(unsteady)))
        warnings.warn(f"stepped sine not steady at {lines_hz[k]:g} Hz: |T| changes {100 * unsteady[k]:+.1f}% between "
                      f"the dwell's last two quarters (> {100 * STEADY_TOLERANCE:g}%); lengthen the dwell",
                      RuntimeWarning, stacklevel=2)
    return np.asarray(T), unsteady


def sdof_fit(f, T, f0):
    """Fit one mode plus a complex constant, ``A / (1 - (f/fn)^2 + 2j zeta f/fn) + C``, to `T`.

    The same quasi-linear estimator for every level (L0, L1, L2): LSCF, half-power and circle fit
    refuse or return spurious poles on this heavily damped, amplitude-dependent mode even on
    L1's noise-free FRF (BENCHMARKS.md, L1 vs reduced L2).

    Parameters
    ----------
    f : array_like
        Line frequencies, Hz (at least 4: 6 real unknowns).
    T : array_like
        Complex transmissibility at `f`.
    f0 : float
        Starting natural frequency, Hz (searched within +-30%).

    Returns
    -------
    fn_hz, zeta, zeta_sigma, rms_misfit : float
        ``zeta_sigma`` is the 1-sigma of the least-squares fit.
    """
    f, T = np.asarray(f, float), np.asarray(T, complex)
    if f.size < 4:
        raise InputError(f"a one-mode fit needs at least 4 lines, got {f.size}")

    def res(p):
        r = f / p[0]
        d = (p[2] + 1j * p[3]) / (1 - r ** 2 + 2j * p[1] * r) + (p[4] + 1j * p[5]) - T
        return np.concatenate([d.real, d.imag])
    lo, hi = [0.7 * f0, 1e-3, -50, -50, -50, -50], [1.3 * f0, 0.6, 50, 50, 50, 50]
    best = min((least_squares(res, [f0, z, 0.0, 0.5, 1.0, 0.0], bounds=(lo, hi)) for z in (0.02, 0.05, 0.1, 0.2)),
               key=lambda s: s.cost)
    s2 = 2 * best.cost / max(best.fun.size - 6, 1)
    sigma = np.sqrt(np.diag(np.linalg.pinv(best.jac.T @ best.jac) * s2))
    return float(best.x[0]), float(best.x[1]), float(sigma[1]), float(np.sqrt(2 * best.cost / best.fun.size))


def mode1_scene(n_rep=16, dt_us=1.0, dwell_s=0.08, lines_hz=MODE1_LINES_HZ):
    """The paper's centre-patch scene (75% fill), stepped sine across mode (1,1).

    The excitation dwells :data:`LEAD_IN_DWELLS` times at the first line before `lines_hz`.

    Parameters
    ----------
    n_rep : int
        Representative cells.
    dt_us : float
        Nominal time step, us (rounded down to ``1/(fs k)``).
    dwell_s : float
        Seconds per line.
    """
    from hcdamp.dem.coupling.scene import read_scene_dict, scene_from_dict

    d = read_scene_dict()
    fs = float(d.get("output", {}).get("fs_hz", 12800.0))
    d["patch"] = [dict(d["patch"][0], n_rep=int(n_rep))]
    d["particles"] = dict(d["particles"], dt_s=1.0 / (fs * math.ceil(1e6 / (fs * dt_us) - 1e-9)), settle_s=L2_SETTLE_S)
    d["excitation"] = {"kind": "stepped-sine", "amplitude_g": d["excitation"].get("amplitude_g", 0.5),
                       "frequencies_hz": [float(lines_hz[0])] * LEAD_IN_DWELLS + [float(v) for v in lines_hz],
                       "dwell_s": float(dwell_s)}
    return scene_from_dict(d)


def l2_case(n_rep, dt_us, dwell_s, cache_dir=None, progress=False):
    """One L2 run of :func:`mode1_scene` reduced by :func:`sdof_fit` at 1Z; cached and resumable.

    Parameters
    ----------
    n_rep, dt_us, dwell_s
        See :func:`mode1_scene`.
    cache_dir : path, optional
        Folder for ``l2_<scene hash>.json`` (a finished case is read back, not re-run) and the
        run's checkpoint (a killed case resumes from it).

    Returns
    -------
    dict
        ``n_rep``, ``dt_s``, ``dwell_s``, ``cpu_s`` (the L2 run's own process CPU time), ``fn_hz``,
        ``zeta``, ``zeta_sigma``, ``rms``, ``unsteady`` (largest, see
        :func:`stepped_transmissibility`), ``abs_T`` (per line), ``cells_per_representative``.
    """
    from hcdamp.dem.coupling.checkpoint import fingerprint
    from hcdamp.dem.coupling.transient import simulate_l2

    scene = mode1_scene(n_rep, dt_us, dwell_s)
    lines = list(scene.excitation.frequencies_hz)[LEAD_IN_DWELLS:]
    path = ckpt = None
    if cache_dir is not None:
        key = fingerprint(scene.identity())[:16]
        path, ckpt = Path(cache_dir) / f"l2_{key}.json", Path(cache_dir) / f"l2_{key}.ckpt.npz"
        if path.exists():
            return json.loads(path.read_text())
        path.parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="no retained mode has label")  # modes <= 2 x 175 Hz only
        rec = simulate_l2(scene, checkpoint=ckpt, resume=ckpt is not None and ckpt.exists(), progress=progress,
                          checkpoint_every_s=120.0)
    T, unsteady = stepped_transmissibility(rec.isel(time=slice(LEAD_IN_DWELLS * rec.sizes["time"] // (len(lines) + LEAD_IN_DWELLS), None)),
                                           lines)
    fn, zeta, sigma, rms = sdof_fit(lines, T, 160.0)
    out = {"n_rep": int(n_rep), "dt_s": float(scene.dt), "dwell_s": float(dwell_s), "cpu_s": float(rec.attrs["cpu_s"]),
           "fn_hz": fn, "zeta": zeta, "zeta_sigma": sigma, "rms": rms, "unsteady": float(np.max(np.abs(unsteady))),
           "unsteady_per_line": [float(v) for v in unsteady],
           "abs_T": [float(v) for v in np.abs(T)], "lines_hz": lines,
           "cells_per_representative": float(scene.patches[0].cells / int(n_rep))}
    if path is not None:
        with atomic_path(path, suffix=".json") as tmp:
            Path(tmp).write_text(_json_dumps(out, indent=1))
    return out


def l2_tradeoff(grid="quick", n_sides=(2, 4), cache_dir=None, progress=False):
    """Mode (1,1) damping by the same stepped-sine fit for L0, L1 with one and two harmonics ("L1-2h"; per
    points/side) and L2 (per knobs).

    Parameters
    ----------
    grid : str or sequence of (n_rep, dt_us, dwell_s)
        L2 runs, or a key of :data:`L2_GRIDS`.
    n_sides : sequence of int
        L1 points per patch side.
    cache_dir : path, optional
        L2 case cache and checkpoints (:func:`l2_case`).
    progress : bool
        L2 progress bars on stderr.

    Returns
    -------
    xarray.Dataset
        Over ``run``: ``run_level``, ``run_n_rep``, ``run_dt_s``, ``run_dwell_s``, ``run_n_side``,
        ``run_cpu_s``, ``run_fn_hz``, ``run_zeta``, ``run_zeta_sigma``, ``run_unsteady``,
        ``run_error`` (|zeta / zeta_ref - 1|), ``run_pareto``; attr ``l2_reference``: the most
        converged L2 run - the smallest dt, then the longest dwell, then the most cells.
    """
    from hcdamp.dem.coupling.harmonic import solve_scene
    from hcdamp.dem.coupling.lumped import simulate_l0

    cases = L2_GRIDS[grid] if isinstance(grid, str) else tuple(grid)
    if not cases or any(int(n) < 1 or dt <= 0 or dw <= 0 for n, dt, dw in cases):
        raise InputError("give at least one L2 case (n_rep >= 1, dt_us > 0, dwell_s > 0)")
    rows = []
    scene = mode1_scene(int(cases[0][0]), *cases[0][1:])
    lines = list(scene.excitation.frequencies_hz)[LEAD_IN_DWELLS:]
    t = time.process_time()
    _, frf0 = simulate_l0(scene)
    cpu = time.process_time() - t
    rows.append(("L0", 0, np.nan, np.nan, 0, cpu, sdof_fit(lines, frf0.frf.sel(response="1Z").values[:, 0], 160.0), 0.0))
    for n in n_sides:
        for level, harmonics in (("L1", 1), ("L1-2h", 2)):
            t = time.process_time()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # map-range notes; the fit is what is compared
                sol, _ = solve_scene(scene, n_side=int(n), frequency_hz=lines, harmonics=harmonics)
            cpu = time.process_time() - t
            rows.append((level, 0, np.nan, np.nan, int(n), cpu,
                         sdof_fit(lines, sol.frf.sel(response="1Z").values[:, 0], 160.0), 0.0))
    for n, dt, dw in cases:
        c = l2_case(int(n), float(dt), float(dw), cache_dir=cache_dir, progress=progress)
        rows.append(("L2", c["n_rep"], c["dt_s"], c["dwell_s"], 0, c["cpu_s"],
                     (c["fn_hz"], c["zeta"], c["zeta_sigma"], c["rms"]), c["unsteady"]))
    level, n_rep, dt_s, dwell, n_side, cpu, fit, unsteady = (np.array(v) for v in zip(*rows))
    fit = np.array([list(v) for v in fit])
    l2 = np.flatnonzero(level == "L2")
    ref = min(l2, key=lambda i: (dt_s[i], -dwell[i], -n_rep[i]))
    err = np.abs(fit[:, 1] / fit[ref, 1] - 1)
    front = np.zeros(level.size, bool)
    front[pareto_front(cpu, err)] = True
    return xr.Dataset(
        {"run_level": ("run", level.astype(str)), "run_n_rep": ("run", n_rep.astype(int)),
         "run_dt_s": ("run", dt_s.astype(float), {"units": "s"}), "run_dwell_s": ("run", dwell.astype(float), {"units": "s"}),
         "run_n_side": ("run", n_side.astype(int)), "run_cpu_s": ("run", cpu.astype(float), {"units": "s"}),
         "run_fn_hz": ("run", fit[:, 0], {"units": "Hz"}), "run_zeta": ("run", fit[:, 1], {"units": "1"}),
         "run_zeta_sigma": ("run", fit[:, 2], {"units": "1"}), "run_unsteady": ("run", unsteady.astype(float)),
         "run_error": ("run", err, {"units": "1"}), "run_pareto": ("run", front)},
        coords={"run": np.arange(level.size)},
        attrs={"l2_reference": f"L2, N_rep {n_rep[ref]}, dt {1e6 * dt_s[ref]:.3g} us, dwell {dwell[ref]:g} s",
               "l2_lines_hz": lines},
    )


def simulator_tradeoff_runs(ds):
    """The ``run`` part of a :func:`simulator_tradeoff` Dataset as JSON-ready dicts (None for n/a)."""
    def val(name, i, cast):
        v = ds[f"run_{name}"].values[i]
        return None if (cast is float and not np.isfinite(v)) else cast(v)
    return [{"level": str(ds["run_level"].values[i]), "n_rep": val("n_rep", i, int), "dt_s": val("dt_s", i, float),
             "dwell_s": val("dwell_s", i, float), "n_side": val("n_side", i, int), "cpu_s": val("cpu_s", i, float),
             "fn_hz": val("fn_hz", i, float), "zeta": val("zeta", i, float), "zeta_sigma": val("zeta_sigma", i, float),
             "unsteady": val("unsteady", i, float), "error": val("error", i, float),
             "pareto": bool(ds["run_pareto"].values[i])} for i in range(ds.sizes["run"])]


def simulator_tradeoff_figure(ds):
    """Left: CPU vs damping error against the experiment per level; middle: L1 knobs against the finest L1;
    right (with L2): mode (1,1) by the same stepped-sine fit, every level against the most converged L2."""
    with_l2 = "run" in ds.dims
    fig = Figure(figsize=(15.0 if with_l2 else 10.0, 4.8), layout="constrained")
    axes = fig.subplots(1, 3 if with_l2 else 2)
    cpu = ds["cpu_s"].values
    l1 = ds["level"].values == "L1"
    for ax, var, front, sel, ylabel in (
            (axes[0], "error_vs_exp", "pareto", np.ones_like(l1), "mean |damping error| vs Table 5 experiment (%)"),
            (axes[1], "error_vs_reference", "pareto_reference", l1,
             f"mean |damping change| vs {ds.attrs['reference']} (%)")):
        err = 100 * ds[var].values
        for i in np.flatnonzero(sel):
            lv = str(ds["level"].values[i])
            label = "L0 (rigid mass)" if lv == "L0" else (
                f"L1, {ds['n_side'].values[i]}x{ds['n_side'].values[i]} points, {ds['resolution_hz'].values[i]:g} Hz")
            ax.scatter(cpu[i], max(err[i], 1e-3), color=f"C{i}", marker="s" if lv == "L0" else "o", s=45, label=label)
        mark_pareto(ax, cpu, np.maximum(err, 1e-3), ds[front].values)
        ax.set_xlabel("CPU time (s, modal plate built once outside)")
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    if with_l2:
        _l2_panel(axes[2], ds)
    fig.suptitle(f"Simulator levels, paper scene at {ds.attrs['fill']:g} fill ({ds.attrs['mesh']} mesh; "
                 "each reference case is plotted at the axis floor)", fontsize=9)
    return fig


def _l2_panel(ax, ds):
    """Mode (1,1) damping error vs CPU for L0, L1 and the L2 knobs (colour: dt, size: dwell, text: N_rep)."""
    floor = 1e-2
    cpu, err = ds["run_cpu_s"].values, np.maximum(100 * ds["run_error"].values, floor)
    level = ds["run_level"].values
    dts = sorted({float(v) for v in ds["run_dt_s"].values[level == "L2"]})
    dwells = sorted({float(v) for v in ds["run_dwell_s"].values[level == "L2"]})
    seen = set()
    for i in range(level.size):
        lv = str(level[i])
        if lv == "L0":
            ax.scatter(cpu[i], err[i], marker="s", color="k", s=45, label="L0 (rigid mass)")
        elif lv in ("L1", "L1-2h"):
            n = int(ds["run_n_side"].values[i])
            name = "L1 (harmonic balance)" if lv == "L1" else "L1, two harmonics"
            ax.scatter(cpu[i], err[i], marker="^" if lv == "L1" else "v", color="C3" if lv == "L1" else "C6", s=45,
                       label=name if lv not in seen else None)
            ax.annotate(f"{n}x{n}", (cpu[i], err[i]), fontsize=6, xytext=(3, 3), textcoords="offset points")
        else:
            dt, dw = float(ds["run_dt_s"].values[i]), float(ds["run_dwell_s"].values[i])
            key = (dt, dw)
            ax.scatter(cpu[i], err[i], marker="o", color=f"C{dts.index(dt)}", s=25 + 30 * dwells.index(dw),
                       label=f"L2, dt {1e6 * dt:.3g} us, dwell {dw:g} s" if key not in seen else None)
            ax.annotate(str(int(ds["run_n_rep"].values[i])), (cpu[i], err[i]), fontsize=6, xytext=(3, -8),
                        textcoords="offset points")
            seen.add(key)
        seen.add(lv)
    mark_pareto(ax, cpu, err, ds["run_pareto"].values)
    ax.set_xlabel("CPU time (s; L2: whole run, numbers = N_rep)")
    ax.set_ylabel(f"(1,1) |damping error| vs {ds.attrs['l2_reference']} (%)", fontsize=8)
    ax.set_title("mode (1,1), stepped sine " + "/".join(f"{v:g}" for v in ds.attrs["l2_lines_hz"]) + " Hz,\n"
                 "the same one-mode fit for every level", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6)
