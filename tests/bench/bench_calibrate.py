"""Cost and accuracy of ``hcdamp calibrate`` on Table 5 and of a calibrated prediction (hand-run).

    python tests/bench/bench_calibrate.py OUT_DIR [--repeat 3] [--workers 2]

1. Calibration on Table 5's experiment (every candidate, default estimator), wall time
   (median of --repeat); writes OUT_DIR/cal.json and prints every candidate's
   leave-one-fill-out table (the acceptance numbers).
2. Interpolation error of the forward model at the chosen posterior's representative
   points (direct L1 evaluation vs the cubic interpolation between nodes), per datum.
3. ``hcdamp simulate --fidelity L1 --json`` with and without ``--calibration``: wall time,
   median of --repeat, side by side, and their ratio.
4. The forward model's line spacing: every estimator at 1 Hz lines (the default) against
   0.5 Hz, at Table 5's fills and acting mass fractions 1/7, 1/4, 1/2.
"""

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    from hcdamp.validation.calibration import calfile, forward, posterior, run
    from hcdamp.validation.calibration.parameters import PARAMETERS, nodes, values

    test = calfile.read_test()
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        cal = run.calibrate(test, workers=a.workers)
        times.append(time.perf_counter() - t0)
    calfile.write_calibration(cal, out / "cal.json")
    print(f"calibration wall s: {[round(t, 1) for t in times]} median {statistics.median(times):.1f} "
          f"({cal['evaluations']} forward evaluations, workers {a.workers})")
    for c in cal["candidates"]:
        cv = c["cv"]
        print(f"{c['name']:<40} CV {cv['mean_abs_error']:.3f} worst fold {cv['worst_fold_mean_abs_error']:.3f} "
              f"cover {cv['coverage_90']:.2f} in-sample {c['in_sample_mean_abs_error']:.3f} "
              f"folds {[round(f['mean_abs_error'], 3) for f in cv['folds']]} "
              + "; ".join(f"{p['name']} {p['median']:.3g} {p['interval_90']}" for p in c["posterior"]))
    print("chosen:", cal["chosen"])
    # 2. interpolation error at the representative points
    names = cal["chosen"]["parameters"]
    rigs = [forward.make_rig(run.configuration_scene(test, c)) for c in test["configurations"]]
    node_sets = [nodes(n, run.N_NODES) for n in names]
    errs = []
    for p in cal["prediction"]["points"]:
        v = values(names, [p["values"][n] for n in names])
        for ci, rig in enumerate(rigs):
            direct = forward.observation(forward.evaluate(rig, v), cal["forward_model"]["estimator"])[0]
            table = []
            for idx in np.ndindex(*[len(n) for n in node_sets]):
                r = forward.evaluate(rig, values(names, [node_sets[k][i] for k, i in enumerate(idx)]))
                table.append(forward.observation(r, cal["forward_model"]["estimator"])[0])
            table = np.array(table).reshape(tuple(len(n) for n in node_sets) + (-1,))
            interp = posterior.interpolate([np.log(n) for n in node_sets], table,
                                           [np.array([np.log(p["values"][n])]) for n in names])[0]
            errs.append(np.exp(interp - direct) - 1)
        break  # one representative point per configuration (the node tables cost as much as a calibration)
    errs = np.array(errs)
    print(f"interpolation error at {names} = {cal['prediction']['points'][0]['values']}: "
          f"max |rel| {np.nanmax(np.abs(errs)):.4f}, per datum {np.round(errs, 4).tolist()}")
    # 3. prediction cost
    cmd = [sys.executable, "-m", "hcdamp.validation.cli", "simulate", "--fidelity", "L1", "--json"]
    plain, calibrated = [], []
    for _ in range(a.repeat):
        for extra, store in (([], plain), (["--calibration", str(out / "cal.json")], calibrated)):
            t0 = time.perf_counter()
            subprocess.run(cmd + extra, check=True, capture_output=True)
            store.append(time.perf_counter() - t0)
    mp, mc = statistics.median(plain), statistics.median(calibrated)
    print(f"simulate L1 wall s: uncalibrated {[round(t, 2) for t in plain]} median {mp:.2f}; "
          f"calibrated {[round(t, 2) for t in calibrated]} median {mc:.2f}; ratio {mc / mp:.2f}")
    json.dump({"calibration_s": times, "simulate_s": plain, "simulate_calibrated_s": calibrated},
              open(out / "bench.json", "w"))
    # 4. line spacing
    worst = dict.fromkeys(forward.ESTIMATORS, 0.0)
    for c in test["configurations"]:
        scene = run.configuration_scene(test, c)
        fine, default = forward.make_rig(scene, 0.5), forward.make_rig(scene, forward.FORWARD_RESOLUTION_HZ)
        for a in (1 / 7, 0.25, 0.5):
            v = values(("acting_mass_fraction",), (a,))
            x, y = forward.evaluate(default, v), forward.evaluate(fine, v)
            for e in worst:
                worst[e] = max(worst[e], float(np.nanmax(np.abs(x[e] / y[e] - 1))))
    print(f"{forward.FORWARD_RESOLUTION_HZ:g} Hz lines against 0.5 Hz, largest relative difference: "
          + ", ".join(f"{e} {100 * w:.2f}%" for e, w in worst.items()))


if __name__ == "__main__":
    main()
