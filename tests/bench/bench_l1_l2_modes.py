"""L1 against L2 on all four excited modes, centre patch 75% (issue 7's cross-validation).

For each excited mode, L1 (harmonic balance, shipped maps) locates the hump of the 1Z/base
transmissibility and its half-power band; six lines across the band are then run by L2 (the
coupled transient, stepped sine, N_rep representative cells, one run per mode and N_rep, cached
as JSON in OUT_DIR) and by L1 at the same lines.  Both are reduced by the same one-mode fit
(``validation.studies.simulator_tradeoff.sdof_fit``: one mode + a complex constant, least squares
on the six complex points); the table gives ζ of each and their ratio.  L2's CPU time is the run's
own process CPU; L1's is the harmonic balance at the six lines with the modal plate prebuilt.  Each case's
scene retains the plate's modes up to twice its top line (the scene rule), L1 and L2 alike.

Run by hand (one process per mode group to use both cores):

    /work/venv/bin/python tests/bench/bench_l1_l2_modes.py OUT_DIR N_REP [N_REP ...] [--modes "(1,1)" "(3,1)" ...]
    /work/venv/bin/python tests/bench/bench_l1_l2_modes.py OUT_DIR --table N_REP [N_REP ...]
"""

import argparse
import json
import os
from pathlib import Path
import tempfile
import time
import warnings

import numpy as np
from scipy.signal import find_peaks

from data.atomic import atomic_path
from dem.coupling import harmonic
from dem.coupling.modal import modal_plate
from dem.coupling.transient import simulate_l2
from validation.studies.simulator_tradeoff import LEAD_IN_DWELLS, mode1_scene, sdof_fit, stepped_transmissibility

MODES = ("(1,1)", "(3,1)", "(1,3)", "(3,3)")
LINES = 6
DWELL_S = 0.1


def l1_humps(scene, plate_and_modes):
    """Per excited mode: L1's 1Z peak nearest its eigenfrequency and six lines across its half-power band
    (bounded by the neighbouring minima), Hz, from a 1 Hz L1 sweep."""
    f = np.arange(100.0, 1000.0, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol, eq = harmonic.solve_scene(scene, frequency_hz=f, plate_and_modes=plate_and_modes)
    mag = np.abs(sol.frf.sel(response="1Z").values[:, 0])
    labels = [str(v) for v in eq.label.values]
    out = {}
    for label in MODES:
        f_eq = float(eq.frequency.values[labels.index(label)])
        peaks = find_peaks(mag)[0]
        k = peaks[np.argmin(np.abs(f[peaks] - f_eq))]  # the local maximum nearest L1's eigenfrequency
        lo = k
        while lo > 0 and mag[lo - 1] < mag[lo] and mag[lo] > mag[k] / np.sqrt(2):
            lo -= 1
        hi = k
        while hi < f.size - 1 and mag[hi + 1] < mag[hi] and mag[hi] > mag[k] / np.sqrt(2):
            hi += 1
        out[label] = {"peak_hz": float(f[k]), "l1_eigen_hz": f_eq,
                      "l1_eigen_zeta": float(eq.damping_ratio.values[labels.index(label)]),
                      "lines_hz": [float(round(v, 1)) for v in np.linspace(f[lo], f[hi], LINES)]}
    return out


def run_case(out_dir, label, lines, n_rep, guess_hz):
    """L2 and L1 at the lines of one mode; cached in OUT_DIR."""
    path = Path(out_dir) / f"{label.strip('()').replace(',', '')}_n{n_rep}.json"
    if path.exists():
        return json.loads(path.read_text())
    scene = mode1_scene(n_rep, 1.0, DWELL_S, lines)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="no retained mode has label")
        warnings.filterwarnings("ignore", message="2 retained modes have label")
        c0 = time.process_time()
        rec = simulate_l2(scene, progress=False)
        l2_cpu = time.process_time() - c0
        n_lead = LEAD_IN_DWELLS * rec.sizes["time"] // (len(lines) + LEAD_IN_DWELLS)
        t2, unsteady = stepped_transmissibility(rec.isel(time=slice(n_lead, None)), lines)
        pm = modal_plate(scene)  # the case's own retained modes (up to 2x its top line), as L2 uses
        c0 = time.process_time()
        sol, _ = harmonic.solve_scene(scene, frequency_hz=np.asarray(lines), plate_and_modes=pm)
        l1_cpu = time.process_time() - c0
    t1 = sol.frf.sel(response="1Z").values[:, 0]
    fits = {lvl: dict(zip(("fn_hz", "zeta", "zeta_sigma", "rms"), sdof_fit(lines, T, guess_hz)))
            for lvl, T in (("L2", t2), ("L1", t1))}
    out = {"mode": label, "n_rep": n_rep, "dwell_s": DWELL_S, "lines_hz": list(lines),
           "L2_abs_T": np.abs(t2).tolist(), "L1_abs_T": np.abs(t1).tolist(),
           "L2_unsteady": float(np.max(np.abs(unsteady))), "l2_cpu_s": l2_cpu, "l1_cpu_s": l1_cpu, "fit": fits,
           "cells_per_representative": float(scene.cells_per_representative(scene.patches[0]))}
    with atomic_path(path, suffix=".json") as tmp:
        Path(tmp).write_text(json.dumps(out, indent=1))
    return out


def table(out_dir, n_reps):
    """Markdown table of every cached case."""
    print("| mode | lines Hz | N_rep | L2 ζ ± 1σ | L1 ζ ± 1σ | L1/L2 − 1 | L2 fn / L1 fn Hz | L2 CPU s | L1 CPU s | L2 unsteady |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label in MODES:
        for n in n_reps:
            path = Path(out_dir) / f"{label.strip('()').replace(',', '')}_n{n}.json"
            if not path.exists():
                continue
            c = json.loads(path.read_text())
            a, b = c["fit"]["L2"], c["fit"]["L1"]
            print(f"| {label} | {c['lines_hz'][0]:g}–{c['lines_hz'][-1]:g} | {n} | {a['zeta']:.4f} ± {a['zeta_sigma']:.4f} "
                  f"| {b['zeta']:.4f} ± {b['zeta_sigma']:.4f} | {100 * (b['zeta'] / a['zeta'] - 1):+.1f}% "
                  f"| {a['fn_hz']:.1f} / {b['fn_hz']:.1f} | {c['l2_cpu_s']:.0f} | {c['l1_cpu_s']:.2f} "
                  f"| {100 * c['L2_unsteady']:.1f}% |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out_dir")
    ap.add_argument("n_rep", type=int, nargs="+")
    ap.add_argument("--modes", nargs="+", default=list(MODES))
    ap.add_argument("--table", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    if args.table:
        table(args.out_dir, args.n_rep)
        return
    base = mode1_scene(args.n_rep[0], 1.0, DWELL_S, (150.0, 1000.0))  # modes retained to 2000 Hz
    pm = modal_plate(base)
    humps_path = Path(args.out_dir) / "humps.json"
    if not humps_path.exists():
        with atomic_path(humps_path, suffix=".json") as tmp:
            Path(tmp).write_text(json.dumps(l1_humps(base, pm), indent=1))
    humps = json.loads(humps_path.read_text())
    for label in args.modes:
        for n in args.n_rep:
            c = run_case(args.out_dir, label, humps[label]["lines_hz"], n, humps[label]["peak_hz"])
            print(label, n, json.dumps(c["fit"]), flush=True)


if __name__ == "__main__":
    os.environ.setdefault("HCDAMP_CACHE", tempfile.mkdtemp())
    main()
