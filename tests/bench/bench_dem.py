"""Cell DEM speed against LIGGGHTS 3.8 on the same scene, side by side (run by hand).

Scene: one closed hexagonal cell (4.76 mm x 25.4 mm), 36 acrylic spheres, Hertz-Tsuji +
Mindlin history, walls vibrating at 160 Hz, 5 g, dt = 1 us (the peer deck in
/work/shared/peers/liggghts).  LIGGGHTS is timed as the difference of two run lengths, so
start-up and settling cancel; both engines are timed by CPU time of their process (the
machine is shared) and by wall time.  Then the thread scaling of ``run_harmonic`` on
128 cells, 1 vs 2 threads.

    /work/venv/bin/python tests/bench/bench_dem.py [--repeats 3] [--out tests/bench/out]
"""

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from dem.particles.engine import CellEnsemble

PEER = Path("/work/shared/peers/liggghts")
OMEGA = 2 * np.pi * 160
AMP = 5 * 9.81 / OMEGA**2


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def liggghts_run(workdir, nvib):
    """(CPU s, wall s) of one LIGGGHTS run of `nvib` vibration steps after 20000 settling steps."""
    cpu0, t0 = children_cpu(), time.perf_counter()
    subprocess.run(["liggghts", "-in", "in.vib", "-var", "scene", "cell1", "-var", "nsettle", "20000",
                    "-var", "nvib", str(nvib), "-var", "gacc", "5.0", "-var", "freq", "160",
                    "-var", "measure", "0", "-log", "none"], cwd=workdir, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return children_cpu() - cpu0, time.perf_counter() - t0


def liggghts_rate(repeats, short=50_000, long=150_000):
    """Median particle-steps/s of LIGGGHTS (CPU-time and wall-time based)."""
    work = Path(tempfile.mkdtemp(prefix="lig_bench_"))
    for name in ("gen_inputs.py", "in.vib"):
        shutil.copy(PEER / name, work / name)
    subprocess.run(["python3", "-c", "import gen_inputs as g; g.cells_scene(1, 'cell1')"], cwd=work, check=True,
                   stdout=subprocess.DEVNULL)
    cpu, wall = [], []
    for _ in range(repeats):
        c1, w1 = liggghts_run(work, short)
        c2, w2 = liggghts_run(work, long)
        cpu.append(36 * (long - short) / (c2 - c1))
        wall.append(36 * (long - short) / (w2 - w1))
    shutil.rmtree(work)
    return statistics.median(cpu), statistics.median(wall)


def hcdamp_rate(cells, steps, repeats, threads):
    """Median particle-steps/s of ``run_harmonic`` (CPU-time and wall-time based)."""
    numba.set_num_threads(threads)
    ens = CellEnsemble(36, cells, seed=0)
    ens.settle()
    ens.run_harmonic(AMP, OMEGA, 2000)  # compile and start the bed moving
    cpu, wall = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        ens.run_harmonic(AMP, OMEGA, steps)
        cpu.append(36 * cells * steps / (time.process_time() - c0))
        wall.append(36 * cells * steps / (time.perf_counter() - t0))
    return statistics.median(cpu), statistics.median(wall)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="tests/bench/out")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {"nproc": os.cpu_count(), "load_avg_start": os.getloadavg()}
    res["liggghts_cpu"], res["liggghts_wall"] = liggghts_rate(args.repeats)
    res["hcdamp_1cell_cpu"], res["hcdamp_1cell_wall"] = hcdamp_rate(1, 200_000, args.repeats, 1)
    res["hcdamp_128cells_1thread_wall"] = hcdamp_rate(128, 2_000, args.repeats, 1)[1]
    res["hcdamp_128cells_2threads_wall"] = hcdamp_rate(128, 2_000, args.repeats, 2)[1]
    res["load_avg_end"] = os.getloadavg()
    res["ratio_cpu"] = res["hcdamp_1cell_cpu"] / res["liggghts_cpu"]
    res["ratio_wall"] = res["hcdamp_1cell_wall"] / res["liggghts_wall"]
    res["thread_scaling"] = res["hcdamp_128cells_2threads_wall"] / res["hcdamp_128cells_1thread_wall"]
    (out / "bench_dem.json").write_text(json.dumps(res, indent=1))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
