"""The simulator trade-off's L2 grid (issue 7): mode (1,1) damping error vs CPU time over N_rep, dt, dwell.

Runs the ``full`` grid of :data:`hcdamp.validation.studies.simulator_tradeoff.L2_GRIDS` (each case an L2
coupled transient of the paper's centre patch at 75% fill, stepped sine across mode (1,1), reduced by
``sdof_fit``), split over worker processes that share one case cache (finished cases are read back,
a killed case resumes from its checkpoint), then the study with L0 and L1 on the same lines, its
JSON, PNG and a markdown table.  Run by hand:

    python tests/bench/bench_l2_tradeoff.py run CACHE_DIR WORKER N_WORKERS [EXTRA...]
    python tests/bench/bench_l2_tradeoff.py report CACHE_DIR OUT_DIR [EXTRA...]

EXTRA: further cases ``N_REP,DT_US,DWELL_S`` (e.g. ``256,1.0,0.08``) appended to the grid.
"""

import json
import sys
import time
from pathlib import Path

from hcdamp.validation.studies.simulator_tradeoff import (L2_GRIDS, l2_case, simulator_tradeoff, simulator_tradeoff_figure,
                                                   simulator_tradeoff_runs)


def _grid(extra):
    return tuple(L2_GRIDS["full"]) + tuple(tuple(float(v) for v in e.split(",")) for e in extra)


def _cost(case):
    n, dt, dwell = case
    return n * dwell / dt


def run(cache, worker, n_workers, extra):
    """Greedy split by estimated cost (cells x dwell / dt), largest first."""
    grid = sorted(_grid(extra), key=_cost, reverse=True)
    loads, mine = [0.0] * n_workers, []
    for c in grid:
        k = loads.index(min(loads))
        loads[k] += _cost(c)
        if k == worker:
            mine.append(c)
    for n, dt, dwell in sorted(mine, key=_cost):
        t = time.process_time()
        c = l2_case(int(n), dt, dwell, cache_dir=cache)
        print(json.dumps({k: v for k, v in c.items() if k not in ("abs_T", "lines_hz")}),
              f"this process {time.process_time() - t:.1f} CPU-s", flush=True)


def _cached(cache, grid):
    """The cases of `grid` already finished in `cache` (the report never starts an L2 run)."""
    from hcdamp.dem.coupling.checkpoint import fingerprint
    from hcdamp.validation.studies.simulator_tradeoff import mode1_scene

    done = [c for c in grid if (Path(cache) / f"l2_{fingerprint(mode1_scene(*c).identity())[:16]}.json").exists()]
    missing = [c for c in grid if c not in done]
    if missing:
        print(f"not finished (left out): {missing}", file=sys.stderr)
    return done


def report(cache, out, extra):
    t = time.process_time()
    ds = simulator_tradeoff(l2=_cached(cache, _grid(extra)), cache_dir=cache)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    simulator_tradeoff_figure(ds).savefig(out / "tradeoff_simulator.png", dpi=120)
    runs = simulator_tradeoff_runs(ds)
    (out / "tradeoff_simulator_l2.json").write_text(json.dumps({"reference": ds.attrs["l2_reference"], "runs": runs},
                                                               indent=1))
    print("| level | N_rep | dt us | dwell s | L1 pts/side | CPU s | fn Hz | zeta (1,1) ± 1σ | unsteady | |error| vs ref | Pareto |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in runs:
        dt = "–" if r["dt_s"] is None else f"{1e6 * r['dt_s']:.3g}"
        print(f"| {r['level']} | {r['n_rep'] or '–'} | {dt} | "
              f"{r['dwell_s'] or '–'} | {r['n_side'] or '–'} | {r['cpu_s']:.2f} | {r['fn_hz']:.1f} | "
              f"{r['zeta']:.4f} ± {r['zeta_sigma']:.4f} | {100 * r['unsteady']:.1f}% | {100 * r['error']:.2f}% | "
              f"{'*' if r['pareto'] else ''} |")
    print(f"reference: {ds.attrs['l2_reference']}; report {time.process_time() - t:.1f} CPU-s")


if __name__ == "__main__":
    if sys.argv[1] == "run":
        run(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5:])
    else:
        report(sys.argv[2], sys.argv[3], sys.argv[4:])
