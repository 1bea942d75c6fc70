"""Cost and accuracy of ``hcdamp calibrate`` on Table 5 and of a calibrated prediction (hand-run).

    python tests/bench/bench_calibrate.py OUT_DIR [--repeat 3] [--workers 2]

1. Calibration on Table 5's experiment (every candidate, default estimator), wall time
   (median of --repeat); writes OUT_DIR/cal.json and prints every candidate's
   leave-one-fill-out table (the acceptance numbers).
2. Interpolation error of the forward model on the chosen candidate's refined nodes, at the
   posterior's representative points and the median and ends of its 90% interval (direct L1
   evaluation vs the cubic interpolation between nodes).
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
    from hcdamp.validation.calibration.parameters import values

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
    # 2. interpolation error of the chosen candidate on its (refined) nodes, at the representative
    #    points and at the median and ends of each parameter's 90% interval, against direct L1
    names = cal["chosen"]["parameters"]
    chosen = next(c for c in cal["candidates"] if c["name"] == cal["chosen"]["name"])
    node_sets = [np.asarray(chosen["nodes"][n]) for n in names]
    rigs = [forward.make_rig(run.configuration_scene(test, c)) for c in test["configurations"]]
    probes = [[p["values"][n] for n in names] for p in cal["prediction"]["points"]]
    for k in range(3):  # 5%, median, 95% of every parameter together
        probes.append([(p["interval_90"][0], p["median"], p["interval_90"][1])[k] for p in cal["parameters"]])
    est = cal["forward_model"]["estimator"]
    errs = []
    for rig in rigs:
        table = np.array([forward.observation(forward.evaluate(rig, values(names, [node_sets[a][i] for a, i in
                                                                                    enumerate(idx)])), est)[0]
                          for idx in np.ndindex(*[len(n) for n in node_sets])])
        table = table.reshape(tuple(len(n) for n in node_sets) + (-1,))
        for pt in probes:
            direct = forward.observation(forward.evaluate(rig, values(names, pt)), est)[0]
            interp = posterior.interpolate([np.log(n) for n in node_sets], table, [np.array([np.log(v)]) for v in pt])[0]
            errs.append(np.exp(interp - direct) - 1)
    errs = np.array(errs)
    print(f"interpolation error of {names} on {[len(n) for n in node_sets]} nodes at {len(probes)} posterior "
          f"points x {len(rigs)} configurations: max |rel| {np.nanmax(np.abs(errs)):.4f}, "
          f"median {np.nanmedian(np.abs(errs)):.4f}")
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
