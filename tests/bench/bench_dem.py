"""Cell DEM speed against LIGGGHTS 3.8 on the same scene, and its thread scaling (run by hand).

Scene: one closed hexagonal cell (4.76 mm x 25.4 mm), 36 acrylic spheres, Hertz-Tsuji +
Mindlin history, walls vibrating at 160 Hz, 5 g, dt = 1 us (the LIGGGHTS scene in
tests/bench/liggghts: ``scene.py`` writes the cells, ``vib.in`` runs them).

``--part liggghts``: one cell, both engines.  LIGGGHTS is timed as the difference of two
run lengths, so start-up and settling cancel; both engines are timed by the CPU time of
their own process (the machine is shared) and by wall time; ours starts every repeat
from a copy of the same run-in state.

``--part power``: the 5 g peer power with a confidence interval from many independent
cells: ours ``cell_response`` over ``--power-cells`` cells x 1 s (160 cycles after 5 warm-up
cycles; 95 % t-interval over the per-cell means, the cells being independent) and
LIGGGHTS' ``cells<N>`` scene (``--lig-cells`` separate cells in one run, 165 cycles, the
first 5 dropped; 95 % t-interval over 20 blocks of 8 cycles of the per-cell mean power;
``--lig-power FILE`` analyses an existing ``power_cells<N>_g5.0.txt`` instead of running).

``--part phase``: the cost of the steps along the first cycles from rest (16 cells, 1 thread,
CPU time of consecutive 2000-step windows): why short runs just after the start mislead.

``--part threads``: thread scaling of ``run_harmonic`` on 128 and 256 cells.  One ensemble
of the largest size is settled and run in for ``--runin`` cycles (the bed in its steady
vibrating state); every timed run starts from a copy of that state (the 128-cell case
uses its first 128 cells) and advances ``--cycles`` whole cycles, 1 and 2 threads
interleaved (order alternating), ``--repeats`` times; medians.  The cells are independent,
so 1 and 2 threads do bit-identical work: the script asserts that the end states are
equal.  It checks that ``numba.set_num_threads`` reaches the kernel (thread ids seen
inside a prange over the same step function), reports process CPU / wall per run (2.0
when both threads had a core), the load average, the scaling predicted for an idle
machine from the per-cell costs (load imbalance of two contiguous halves, numba's static
split, and of cells handed out one by one), and, as
the side-by-side peer, the same interleaved 1-vs-2 measurement of a perfectly parallel
compute-bound toy kernel: the ceiling this machine offers at that moment.

    python tests/bench/bench_dem.py [--part all|liggghts|threads|power|phase] [--repeats 5] [--out DIR]

``all`` is ``liggghts`` + ``threads``; ``power`` is run on its own (about 45 CPU minutes).
"""

import argparse
import json
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit, prange
from scipy import stats

from hcdamp.dem.particles import kernels as K
from hcdamp.dem.particles.engine import CellEnsemble
from hcdamp.dem.particles.response import cell_response

PEER = Path(__file__).resolve().parent / "liggghts"  # scene.py + vib.in
FREQ = 160.0
OMEGA = 2 * np.pi * FREQ
AMP = 5 * 9.81 / OMEGA**2
CYCLE = 6250  # steps per cycle at 1 us


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def lig_scene(cells, name, workdir):
    """Write the LIGGGHTS scene `name` (`cells` cells) and its input script into `workdir`."""
    subprocess.run([sys.executable, str(PEER / "scene.py"), name, str(workdir)], check=True,
                   stdout=subprocess.DEVNULL)
    shutil.copy(PEER / "vib.in", Path(workdir) / "vib.in")


def liggghts_run(workdir, nvib):
    """(CPU s, wall s) of one LIGGGHTS run of `nvib` vibration steps after 20000 settling steps."""
    cpu0, t0 = children_cpu(), time.perf_counter()
    subprocess.run(["liggghts", "-in", "vib.in", "-var", "scene", "cell1", "-var", "nsettle", "20000",
                    "-var", "nvib", str(nvib), "-var", "gacc", "5.0", "-var", "freq", "160",
                    "-var", "measure", "0", "-log", "none"], cwd=workdir, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return children_cpu() - cpu0, time.perf_counter() - t0


def liggghts_rate(repeats, short=50_000, long=150_000):
    """Median particle-steps/s of LIGGGHTS (CPU-time and wall-time based)."""
    work = Path(tempfile.mkdtemp(prefix="lig_bench_"))
    lig_scene(1, "cell1", work)
    cpu, wall = [], []
    for _ in range(repeats):
        c1, w1 = liggghts_run(work, short)
        c2, w2 = liggghts_run(work, long)
        cpu.append(36 * (long - short) / (c2 - c1))
        wall.append(36 * (long - short) / (w2 - w1))
    shutil.rmtree(work)
    return statistics.median(cpu), statistics.median(wall)


def steady_ensemble(cells, runin_cycles):
    """Settled cells of 36 spheres, run in for `runin_cycles` cycles of the 5 g, 160 Hz motion."""
    ens = CellEnsemble(36, cells, seed=0)
    ens.settle()
    ens.run_harmonic(AMP, OMEGA, runin_cycles * CYCLE)
    return ens


def head(ens, cells):
    """Copy of the first `cells` cells of `ens` (same state, same step count)."""
    new = ens.copy()
    for name in ("ps", "hist_pp", "hist_pw", "nl", "ip", "cp", "en", "kin", "reaction"):
        setattr(new, name, getattr(ens, name)[:cells].copy())
    return new


def timed_run(ens, threads, nsteps, chunksize=0):
    """Advance a copy of `ens` by `nsteps` on `threads` threads: (copy, wall s, CPU s, load avg).

    `chunksize` > 0 hands the cells out in chunks of that many (``numba.parallel_chunksize``)."""
    numba.set_num_threads(threads)
    run = ens.copy()
    load = os.getloadavg()[0]
    with numba.parallel_chunksize(chunksize):
        c0, t0 = time.process_time(), time.perf_counter()
        run.run_harmonic(AMP, OMEGA, nsteps)
        return run, time.perf_counter() - t0, time.process_time() - c0, load


def hcdamp_rate(steps, repeats):
    """Median particle-steps/s of ``run_harmonic`` on one steady cell, 1 thread (CPU, wall)."""
    base = steady_ensemble(1, 5)
    timed_run(base, 1, 10)  # compile
    cpu, wall = [], []
    for _ in range(repeats):
        _, w, c, _ = timed_run(base, 1, steps)
        cpu.append(36 * steps / c)
        wall.append(36 * steps / w)
    return statistics.median(cpu), statistics.median(wall)


@njit(parallel=True, nogil=True)
def _thread_ids(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction, nsteps, dt, ids):
    """``run_steady``'s loop, recording the numba thread id that advanced each cell."""
    for c in prange(ps.shape[0]):
        ids[c] = numba.get_thread_id()
        for _ in range(nsteps):
            K.step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)


@njit(parallel=True, nogil=True)
def _toy(n, m, out):
    """Perfectly parallel compute-bound work: n independent scalar recurrences of m steps."""
    for i in prange(n):
        y = 1.0 + i * 1e-9
        x = 0.0
        for _ in range(m):
            y = y * 0.9999999 + 1e-7
            x += math.sqrt(y)
        out[i] = x


def thread_ids(ens, threads):
    """Distinct numba thread ids that ran the cells of a copy of `ens` with `threads` threads."""
    numba.set_num_threads(threads)
    run = ens.copy()
    ids = np.full(run.cells, -1, dtype=np.int64)
    _thread_ids(*run.arrays(), 200, run.dt, ids)
    return sorted(set(ids.tolist())), ids


def cell_costs(ens, nsteps):
    """CPU seconds of each cell advanced alone (1 thread) from the state of `ens`."""
    numba.set_num_threads(1)
    costs = np.empty(ens.cells)
    for c in range(ens.cells):
        one = ens.copy()
        for name in ("ps", "hist_pp", "hist_pw", "nl", "ip", "cp", "en", "kin", "reaction"):
            setattr(one, name, getattr(ens, name)[c:c + 1].copy())
        c0 = time.process_time()
        one.run_harmonic(AMP, OMEGA, nsteps)
        costs[c] = time.process_time() - c0
    return costs


def thread_scaling(sizes, cycles, repeats, runin, chunksize=0):
    """Interleaved 1- vs 2-thread runs of identical work; see the module docstring."""
    base = steady_ensemble(max(sizes), runin)
    nsteps = cycles * CYCLE
    out = {"threading_layer": None, "cycles_per_run": cycles, "runin_cycles": runin, "chunksize": chunksize,
           "sizes": {}}
    toy = np.empty(64)
    _toy(64, 10, toy)
    for cells in sizes:
        ens = head(base, cells)
        timed_run(ens, 2, 10)  # compile
        out["threading_layer"] = numba.threading_layer()
        ids1, _ = thread_ids(ens, 1)
        ids2, per_cell = thread_ids(ens, 2)
        runs = {1: [], 2: []}
        toy_wall = {1: [], 2: []}
        for r in range(repeats):
            order = (1, 2) if r % 2 == 0 else (2, 1)
            ends = {}
            for t in order:
                run, w, c, load = timed_run(ens, t, nsteps, chunksize)
                runs[t].append(dict(wall_s=w, cpu_s=c, cpu_per_wall=c / w, load1=load))
                ends[t] = run.ps
                numba.set_num_threads(t)
                t0 = time.perf_counter()
                _toy(64, 2_000_000, toy)
                toy_wall[t].append(time.perf_counter() - t0)
            assert np.array_equal(ends[1], ends[2]), "1 and 2 threads did not do identical work"
        costs = cell_costs(ens, nsteps)
        halves = max(costs[:cells // 2].sum(), costs[cells // 2:].sum())  # static split (omp, workqueue)
        busy = [0.0, 0.0]
        for cost in costs:  # cells handed out one at a time to the first free thread
            busy[busy.index(min(busy))] += cost
        med = {t: statistics.median(x["wall_s"] for x in runs[t]) for t in (1, 2)}
        ratios = [a["wall_s"] / b["wall_s"] for a, b in zip(runs[1], runs[2])]
        out["sizes"][cells] = {
            "particle_steps_per_run": 36 * cells * nsteps,
            "thread_ids_1": ids1, "thread_ids_2": ids2,
            "cells_per_thread_2": [int((per_cell == k).sum()) for k in ids2],
            "rate_1thread_wall": 36 * cells * nsteps / med[1],
            "rate_2threads_wall": 36 * cells * nsteps / med[2],
            "scaling_wall_median": med[1] / med[2],
            "scaling_per_repeat": ratios,
            "rate_1thread_cpu": 36 * cells * nsteps / statistics.median(x["cpu_s"] for x in runs[1]),
            "cpu_2threads_over_1thread": statistics.median(x["cpu_s"] for x in runs[2])
            / statistics.median(x["cpu_s"] for x in runs[1]),
            "cpu_per_wall_2threads": statistics.median(x["cpu_per_wall"] for x in runs[2]),
            "cell_cost_cv": float(costs.std() / costs.mean()),
            "predicted_idle_scaling": float(costs.sum() / halves),
            "predicted_idle_scaling_dynamic": float(costs.sum() / max(busy)),
            "toy_scaling_median": statistics.median(toy_wall[1]) / statistics.median(toy_wall[2]),
            "runs": {str(t): runs[t] for t in (1, 2)},
        }
        print(json.dumps({cells: {k: v for k, v in out["sizes"][cells].items() if k != "runs"}}, indent=1),
              flush=True)
    return out


def phase_costs(cells=16, windows=40, steps=2000):
    """CPU particle-steps/s (M) of consecutive `steps`-step windows from the start of the motion, 1 thread."""
    numba.set_num_threads(1)
    ens = CellEnsemble(36, cells, seed=0)
    ens.settle()
    ens.run_harmonic(AMP, OMEGA, 10)  # compile
    rates = []
    for _ in range(windows):
        c0 = time.process_time()
        ens.run_harmonic(AMP, OMEGA, steps)
        rates.append(36 * cells * steps / (time.process_time() - c0) / 1e6)
    return rates


def t_interval(samples, level=0.95):
    """(mean, lo, hi) of the mean of independent `samples` (Student t)."""
    samples = np.asarray(samples, dtype=float)
    half = stats.t.ppf(0.5 + level / 2, samples.size - 1) * samples.std(ddof=1) / math.sqrt(samples.size)
    return float(samples.mean()), float(samples.mean() - half), float(samples.mean() + half)


def liggghts_cells_power(cells, power_file=None, cycles=165, warmup=5, blocks=20):
    """Per-cell mean power (uW) of LIGGGHTS' `cells`-cell scene at 5 g, 160 Hz, with its t-interval."""
    if power_file is None:
        work = Path(tempfile.mkdtemp(prefix="lig_power_"))
        scene = f"cells{cells}"
        lig_scene(cells, scene, work)
        subprocess.run(["liggghts", "-in", "vib.in", "-var", "scene", scene, "-var", "nsettle", "100000",
                        "-var", "nvib", str(cycles * CYCLE), "-var", "gacc", "5.0", "-var", "freq", "160",
                        "-var", "measure", "1", "-log", "none"], cwd=work, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        power_file = work / f"power_{scene}_g5.0.txt"
    rows = np.loadtxt(power_file, comments="#", ndmin=2)
    per_cycle = rows[warmup:cycles, 1] / cells * 1e6  # total wall power of all cells -> per cell, uW
    block_means = [b.mean() for b in np.array_split(per_cycle, blocks)]
    mean, lo, hi = t_interval(block_means)
    return dict(cells=cells, cycles=int(per_cycle.size), blocks=blocks, power_uw=mean, ci_uw=[lo, hi])


def peer_power(cells, lig_cells, lig_file):
    """Ours and LIGGGHTS' 5 g per-cell power (uW) with 95 % intervals; README's 42.8 alongside."""
    t0 = time.process_time()
    ds = cell_response(1.0, FREQ, 5.0, duration_s=1.0, cells=cells, contact="mindlin")
    cpu = time.process_time() - t0
    cell_means = ds.cycle_power_w.mean("cycle").values * 1e6
    mean, lo, hi = t_interval(cell_means)
    ours = dict(cells=cells, cycles=ds.attrs["cycles"], power_uw=mean, ci_uw=[lo, hi],
                cell_sd_uw=float(cell_means.std(ddof=1)), cpu_s=cpu,
                cycle_sd_over_mean=float(ds.cycle_power_w.std().values * 1e6 / mean),
                cell_means_uw=cell_means.tolist())
    res = {"ours": ours, "liggghts_readme_uw": [42.8, 3.5], "liggghts_cells8_session1_uw": [50.3, 2.6]}
    if lig_cells:
        res["liggghts"] = liggghts_cells_power(lig_cells, lig_file)
        res["ratio_to_liggghts_here"] = mean / res["liggghts"]["power_uw"]
    res["ratio_to_readme"] = mean / 42.8
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--part", choices=("all", "liggghts", "threads", "power", "phase"), default="all")
    ap.add_argument("--power-cells", type=int, default=64, help="our cells for --part power")
    ap.add_argument("--lig-cells", type=int, default=32, help="LIGGGHTS cells for --part power (0: skip)")
    ap.add_argument("--lig-power", default=None, help="existing LIGGGHTS power file to analyse")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cycles", type=int, default=1, help="cycles (6250 steps) per timed thread run")
    ap.add_argument("--runin", type=int, default=8, help="cycles run before the thread runs")
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--chunksize", type=int, default=0, help="numba parallel chunk size (0: the layer's default)")
    ap.add_argument("--out", default="tests/bench/out")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    res = {"nproc": os.cpu_count(), "load_avg_start": os.getloadavg()}
    if args.part in ("all", "liggghts"):
        res["liggghts_cpu"], res["liggghts_wall"] = liggghts_rate(args.repeats)
        res["hcdamp_1cell_cpu"], res["hcdamp_1cell_wall"] = hcdamp_rate(200_000, args.repeats)
        res["ratio_cpu"] = res["hcdamp_1cell_cpu"] / res["liggghts_cpu"]
        res["ratio_wall"] = res["hcdamp_1cell_wall"] / res["liggghts_wall"]
    if args.part in ("all", "threads"):
        res["threads"] = thread_scaling(args.sizes, args.cycles, args.repeats, args.runin, args.chunksize)
    if args.part == "phase":
        res["phase_rates_M"] = phase_costs()
    if args.part == "power":
        res["power"] = peer_power(args.power_cells, args.lig_cells, args.lig_power)
    res["load_avg_end"] = os.getloadavg()
    res["run_time_s"] = time.perf_counter() - t_start
    name = "bench_dem.json" if args.part == "all" else f"bench_dem_{args.part}.json"
    (out / name).write_text(json.dumps(res, indent=1))
    summary = {k: v for k, v in res.items() if k != "threads"}
    if "threads" in res:
        summary["threads"] = {n: {k: s[k] for k in ("scaling_wall_median", "cpu_per_wall_2threads",
                                                   "predicted_idle_scaling", "toy_scaling_median",
                                                   "rate_1thread_wall", "rate_2threads_wall")}
                              for n, s in res["threads"]["sizes"].items()}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
