"""Speed versus accuracy of the simulator's levels: damping error against CPU time.

The scene is the paper's centre patch (``data/scenes/paper_centre.toml``, Table 5's fill).
L0 (:func:`dem.coupling.lumped.simulate_l0`: rigidly attached particle mass, the
scene's modal damping) and L1 (:func:`dem.coupling.harmonic.solve_scene`: harmonic
balance with the shipped describing-function maps) over its knobs - representative
points per patch side and frequency step - give the four excited modes' damping; a
case's error is the mean relative damping error against Table 5's experiment at the
scene's fill, and against the finest L1 case (the knobs' own discretisation error).
The modal plate is built once outside the timing (both levels need it).  L2 (the
coupled transient) is not in this study: a damping estimate needs a full virtual test
(minutes even on the smallest scene).
"""

import time

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from data import load_damping_table
from data.errors import InputError
from validation.report.figures import pareto_front


def _scene_damping(modes, labels):
    lab = [str(v) for v in modes["label"].values]
    return np.array([float(modes["damping_ratio"].values[lab.index(x)]) if x in lab else np.nan for x in labels])


def simulator_tradeoff(n_sides=(2, 3, 4), resolutions=(1.0, 0.5), repeats=3):
    """Damping error and CPU time of L0 and of L1 over (points per side, frequency step).

    Parameters
    ----------
    n_sides : sequence of int
        L1 representative points per patch side.
    resolutions : sequence of float
        L1 frequency steps, Hz.
    repeats : int
        CPU time is the median of this many runs.

    Returns
    -------
    xarray.Dataset
        Over ``case``: ``level`` ("L0"/"L1"), ``n_side``, ``resolution_hz``, ``cpu_s``,
        ``damping(case, mode)``, ``error_vs_exp`` and ``error_vs_reference`` (mean
        |relative error| over the modes), ``pareto`` (on error_vs_exp), ``pareto_reference`` (L1 cases, on
        error_vs_reference: the reference itself is on it by construction); ``exp(mode)``;
        attrs ``fill``, ``reference`` (the finest L1 case), ``mesh``.
    """
    from dem.coupling.harmonic import solve_scene
    from dem.coupling.lumped import simulate_l0
    from dem.coupling.modal import modal_plate
    from dem.coupling.scene import load_scene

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
    return xr.Dataset(
        {"level": ("case", level), "n_side": ("case", n_side), "resolution_hz": ("case", res, {"units": "Hz"}),
         "cpu_s": ("case", cpu, {"units": "s"}), "damping": (("case", "mode"), z, {"units": "1"}),
         "error_vs_exp": ("case", err_exp, {"units": "1"}), "error_vs_reference": ("case", err_ref, {"units": "1"}),
         "pareto": ("case", front), "pareto_reference": ("case", front_ref),
         "exp": ("mode", exp, {"long_name": "Table 5 experiment"})},
        coords={"case": np.arange(len(rows)), "mode": np.arange(1, len(labels) + 1), "label": ("mode", labels)},
        attrs={"fill": fill, "mesh": str(scene.mesh), "reference": f"L1, {n_side[ref]}x{n_side[ref]} points, "
                                                                   f"{res[ref]:g} Hz", "repeats": repeats},
    )


def simulator_tradeoff_figure(ds):
    """Left: CPU vs damping error against the experiment per level; right: L1 knobs against the finest L1."""
    fig = Figure(figsize=(10.0, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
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
        on = np.flatnonzero(ds[front].values)
        order = on[np.argsort(cpu[on])]
        ax.step(cpu[order], np.maximum(err[order], 1e-3), "k:", where="post")
        ax.scatter(cpu[order], np.maximum(err[order], 1e-3), s=150, facecolors="none", edgecolors="k",
                   label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("CPU time (s, modal plate built once outside)")
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Simulator levels, paper scene at {ds.attrs['fill']:g} fill ({ds.attrs['mesh']} mesh; "
                 "the reference case is plotted at 0.001%)", fontsize=9)
    return fig
