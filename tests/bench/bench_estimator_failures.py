"""False-alarm and miss rates of the estimators' warnings, and accuracy against time per method.

Run by hand (from the repository root):
    python tests/bench/bench_estimator_failures.py [--clean 20] [--failure-seeds 3] [--eight 12]

* clean cases (:func:`hcdamp.validation.studies.estimator_warnings.clean_case`, seeds 0..clean-1): five random,
  well-separated modes, random damping and shapes, 0.5-1% noise; false-alarm rate = warned among the
  accurate estimates, per method, with a 95% Wilson interval;
* failure cases of the stability maps (:func:`~hcdamp.validation.studies.estimator_warnings.failure_cases`,
  seeds 0..failure_seeds-1): miss rate = neither warned nor null among the wrong or lost estimates;
* eight-mode cases (close pair 1.0-1.2 ζf apart at ζ = 0.010, a shoulder pair ~33 Hz apart with bandwidths
  13-20 Hz, 5% noise; ``tests/ema/test_defaults.py``): modes dropped (no reported mode within 0.5%,
  or 1.5% for the close pair under one peak of the SDOF methods) per method, and CPU time per identification.

Prints Markdown tables to stdout; ``--figure out.png`` also charts accuracy against CPU time.
"""

import argparse
import importlib.util
import time
from pathlib import Path

import numpy as np

from hcdamp.ema.modal import METHODS, identify
from hcdamp.validation.studies import estimator_warnings as ew


def _wilson(k, n, z=1.96):
    """95% Wilson interval of a binomial proportion k/n."""
    if n == 0:
        return (np.nan, np.nan)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(centre - half, 0.0), min(centre + half, 1.0)


def _eight_modes():
    spec = importlib.util.spec_from_file_location(
        "test_defaults", Path(__file__).resolve().parents[1] / "ema" / "test_defaults.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod._eight_modes


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clean", type=int, default=20)
    ap.add_argument("--failure-seeds", type=int, default=3)
    ap.add_argument("--eight", type=int, default=12)
    ap.add_argument("--figure", default=None, help="write the accuracy-vs-CPU chart of the eight-mode cases (.png)")
    args = ap.parse_args()

    for known in (True, False):
        rows = []
        for seed in range(args.clean):
            rows += ew.score(*ew.clean_case(seed, window_known=known))
        print(f"## False alarms on {args.clean} clean cases (5 well-separated modes each), window "
              f"{'known (Hann)' if known else 'unknown (nperseg 0, as from UFF)'}\n")
        print("| method | accurate | warned | false-alarm rate [95% CI] | not accurate |")
        print("|---|---|---|---|---|")
        for m in METHODS:
            r = ew.rates(rows, m)
            lo, hi = _wilson(r["false_alarms"], r["accurate"])
            print(f"| {m} | {r['accurate']} | {r['false_alarms']} | {r['false_alarm_rate']:.1%} "
                  f"[{lo:.1%}, {hi:.1%}] | {r['failures']} ({r['misses']} silent) |")
        print()

    fail = []
    per_case = {}
    for seed in range(args.failure_seeds):
        for name, truth, frf, band in ew.failure_cases(seed):
            got = ew.score(truth, frf, band)
            fail += got
            for g in got:
                per_case.setdefault((name, g["method"]), []).append(g)
    print(f"## Misses on the stability maps' failure cases ({args.failure_seeds} seeds)\n")
    print("| method | failures (wrong, lost, null, error) | silent | miss rate |")
    print("|---|---|---|---|")
    for m in METHODS:
        r = ew.rates(fail, m)
        print(f"| {m} | {r['failures']} | {r['misses']} | {r['miss_rate']:.1%} |")
    print("\n| case | " + " | ".join(METHODS) + " |\n|---|" + "---|" * len(METHODS))
    for name in dict.fromkeys(k[0] for k in per_case):
        cells = []
        for m in METHODS:
            g = per_case[(name, m)]
            labels = {x["status"] + ((" (warned)" if x["flagged"] else "") if x["status"] == "accurate"
                                     else ("" if x["flagged"] else " SILENT")) for x in g}
            cells.append(", ".join(sorted(labels)))
        print(f"| {name} | " + " | ".join(cells) + " |")

    eight = _eight_modes()
    dropped = {m: 0 for m in METHODS}
    cpu = {m: [] for m in METHODS}
    err = {m: [] for m in METHODS}
    for seed in range(args.eight):
        fn, zeta, frf = eight(seed)
        for m in METHODS:
            t0 = time.process_time()
            md = identify(frf, m, n_bootstrap=20)
            cpu[m].append(time.process_time() - t0)
            f, z = md["frequency"].values, md["damping_ratio"].values
            for i, (f0, z0) in enumerate(zip(fn, zeta)):
                k = int(np.argmin(np.abs(f - f0)))
                tol = 0.015 if (m != "lscf" and i in (2, 3)) else 5e-3
                if abs(f[k] / f0 - 1) > tol:
                    dropped[m] += 1
                elif i not in (2, 3) and np.isfinite(z[k]):
                    err[m].append(abs(z[k] / z0 - 1))
    print(f"\n## Eight-mode cases at 5% noise ({args.eight} seeds, {8 * args.eight} modes per method)\n")
    print("| method | modes dropped | median / 90th pct. damping error (other six modes) | CPU s per identify |")
    print("|---|---|---|---|")
    for m in METHODS:
        e = np.array(err[m])
        print(f"| {m} | {dropped[m]} | {np.median(e):.2%} / {np.percentile(e, 90):.2%} | "
              f"{np.median(cpu[m]):.2f} |")
    if args.figure:
        _chart(err, cpu, dropped, args.eight, args.figure)


def _chart(err, cpu, dropped, n_cases, path):
    """Median (marker) and 90th percentile (bar top) damping error against median CPU time, per method."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.subplots()
    for j, m in enumerate(METHODS):
        e, t = 100 * np.array(err[m]), np.median(cpu[m])
        ax.plot([t, t], [np.median(e), np.percentile(e, 90)], color=f"C{j}")
        ax.plot(t, np.median(e), "o", color=f"C{j}", label=f"{m} ({dropped[m]} dropped)")
    ax.set_xlabel("CPU s per identify (median)")
    ax.set_ylabel("|damping error| (%): median, bar to 90th pct.")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Eight modes, 5% noise, {n_cases} random cases", fontsize=9)
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
