"""Spread of the statistics behind the CPU-portable tests (run by hand, not by the test command).

``drift``: the run-in stationarity test's statistic (per-packing drift of kappa at 500 Hz,
1.3 g from cycles 16-32 to 112-128, poured and run-in beds) over several seeds of 8
packings each; prints per-seed means, standard errors and the pooled per-packing s.d.

``circle``: the circle fit on exact SDOF data, on the host and with the data perturbed by
a few ulp (what a different CPU/BLAS may do to the input): worst relative errors.

    python tests/bench/bench_portable.py drift 0,1,2,3,4
    python tests/bench/bench_portable.py level 0,1,2,3,4

``level``: kappa as the map measures it (cycles 4-20 after the start) of a fresh pour and of
the same pour after the run-in, per packing, 8 packings per seed.
    python tests/bench/bench_portable.py circle
"""

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "surrogate"))


def drift(seeds):
    from test_maps import kappa_drift_per_cell  # the test's own statistic, not a copy

    from hcdamp.dem.coupling import surrogate

    out = {}
    for seed in seeds:
        grid = replace(surrogate.DEFAULT_GRID, seed=seed)
        row = {"poured": kappa_drift_per_cell(replace(grid, run_in_cycles=0)).tolist(),
               "run_in": kappa_drift_per_cell(grid).tolist()}
        for k in ("poured", "run_in"):
            d = np.array(row[k])
            row[k + "_mean"], row[k + "_se"] = float(d.mean()), float(d.std(ddof=1) / np.sqrt(d.size))
        out[seed] = row
        print(json.dumps({seed: {k: v for k, v in row.items() if not isinstance(v, list)}}), flush=True)
    for k in ("poured", "run_in"):
        d = np.concatenate([np.array(r[k]) for r in out.values()])
        print(f"{k}: {d.size} packings, mean {d.mean():.4f}, s.d. {d.std(ddof=1):.4f}, "
              f"s.e. of an 8-packing mean {d.std(ddof=1) / np.sqrt(8):.4f}")
    print(json.dumps(out))


def level(seeds):
    from test_maps import kappa_per_cell

    from hcdamp.dem.coupling import surrogate

    diffs = []
    for seed in seeds:
        grid = replace(surrogate.DEFAULT_GRID, seed=seed)
        poured = kappa_per_cell(replace(grid, run_in_cycles=0), 4)
        run_in = kappa_per_cell(grid, 4)
        d = poured - run_in
        diffs.append(d)
        print(json.dumps({seed: {"poured": poured.round(4).tolist(), "run_in": run_in.round(4).tolist(),
                                 "diff_mean": float(d.mean()), "diff_se": float(d.std(ddof=1) / np.sqrt(d.size))}}),
              flush=True)
    d = np.concatenate(diffs)
    print(f"poured - run in: {d.size} packings, mean {d.mean():.4f}, s.d. {d.std(ddof=1):.4f}, "
          f"s.e. of a 16-packing mean {d.std(ddof=1) / 4:.4f}")


def circle():
    from hcdamp.ema import circlefit, lsfd

    f = np.arange(120.0, 1000.0 + 1e-9, 0.5)
    rng = np.random.default_rng(0)
    for zeta in (0.005, 0.02, 0.1):
        h = lsfd.modal_basis(f, [601.3], [zeta]) * np.array([-0.2 + 0.05j, 1.0, 0.01j])
        worst = [0.0, 0.0]
        for draw in range(21):
            hp = h if draw == 0 else h * (1 + 4 * np.finfo(float).eps * rng.standard_normal(h.shape))
            fn, z, _ = circlefit.estimate(hp, f, 600.0, zeta * 1.3)
            worst = [max(worst[0], float(np.max(np.abs(fn / 601.3 - 1)))), max(worst[1], float(np.max(np.abs(z / zeta - 1))))]
            if draw == 0:
                print(f"zeta {zeta}: host rel. error fn {np.abs(fn / 601.3 - 1).max():.2e}, "
                      f"zeta {np.abs(z / zeta - 1).max():.2e}")
        print(f"zeta {zeta}: worst over 20 draws of 4-ulp input noise: fn {worst[0]:.2e}, zeta {worst[1]:.2e}")


if __name__ == "__main__":
    part = sys.argv[1] if len(sys.argv) > 1 else "circle"
    if part == "level":
        level([int(s) for s in (sys.argv[2] if len(sys.argv) > 2 else "0,1,2,3,4").split(",")])
    elif part == "drift":
        drift([int(s) for s in (sys.argv[2] if len(sys.argv) > 2 else "0,1,2,3,4").split(",")])
    else:
        circle()
