"""Cost of L2 checkpointing: the write time of a checkpoint and the overhead at an interval.

Two measurements (hand-run, not collected by the default test command):

1. ``write``: :func:`hcdamp.dem.coupling.checkpoint.save_checkpoint` (temporary file, fsync,
   rename) of the state the paper's centre scene holds half-way through its 99 s sweep
   (the largest array is the recorded modal velocity so far), timed over `--repeat` writes;
   the overhead at an interval ``T`` is ``write time / T``.
2. ``run``: a small coupled scene (the test scene of tests/dem/coupling/test_checkpoint_resume.py)
   run without checkpoints and with a checkpoint after every chunk, side by side, wall and
   CPU time.

3. ``kernel``: CPU time of one chunk of :func:`hcdamp.dem.coupling._coupled_kernel.coupled_chunk`
   from the test scene's state after 3 chunks (median of 5), to compare kernel versions
   (run it in each tree).

Usage::

    python tests/bench/bench_checkpoint.py write [--repeat 5] [--folder DIR]
    python tests/bench/bench_checkpoint.py run
    python tests/bench/bench_checkpoint.py kernel
"""

import argparse
import math
from pathlib import Path
import sys
import tempfile
import time
import warnings

import numpy as np

from hcdamp.dem.coupling.checkpoint import fingerprint, save_checkpoint
from hcdamp.dem.coupling.scene import read_scene_dict, scene_from_dict
from hcdamp.dem.coupling.transient import CHECKPOINT_EVERY_S, CHUNK_SAMPLES, cell_layout, simulate_l2


def paper_state(fraction=0.5):
    """Arrays of a checkpoint of the paper's centre scene `fraction` of the way through its run."""
    from hcdamp.dem.coupling.modal import modal_plate

    scene = scene_from_dict(read_scene_dict())
    _, modes = modal_plate(scene)
    nm = modes.sizes["mode"]
    layout = cell_layout(scene)
    nc, npmax = layout["x"].size, int(layout["particles"].max())
    npair = npmax * (npmax - 1) // 2
    n_samples = int(math.ceil((scene.excitation.duration_s + scene.settle_s) * scene.fs))
    done = int(fraction * n_samples) // CHUNK_SAMPLES * CHUNK_SAMPLES
    rng = np.random.default_rng(0)  # incompressible like real states
    state = {f"dem_{i}": rng.standard_normal(s) for i, s in enumerate(
        [(nc, 19, npmax), (nc, npair, 4), (nc, npmax * 8, 4)])}
    state.update(dem_3=np.zeros((nc, npair, 3), np.int32), dem_4=np.zeros((nc, 4), np.int64),
                 dem_5=rng.standard_normal((nc, 21)), dem_6=rng.standard_normal((nc, 6)),
                 dem_7=rng.standard_normal((nc, 6)), dem_8=rng.standard_normal((nc, 3)),
                 A=rng.standard_normal((nm, 2, 2)), B=rng.standard_normal((nm, 2)), gamma=rng.standard_normal(nm),
                 rows=rng.standard_normal((nc, 3, nm)), srows=rng.standard_normal((13, nm)),
                 q=rng.standard_normal(nm), qd=rng.standard_normal(nm), base=np.zeros(2), g_dem=np.zeros(nm),
                 out_qd=rng.standard_normal((done, nm)), out_vb=rng.standard_normal(done),
                 chunk=np.int64(done // CHUNK_SAMPLES), cpu_s=np.float64(0.0))
    return scene, state


def bench_write(repeat, folder):
    scene, state = paper_state()
    size = sum(np.asarray(a).nbytes for a in state.values())
    fp = fingerprint(scene.identity())
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        path = Path(tmp) / "run.ckpt.npz"
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            save_checkpoint(path, fp, state)
            times.append(time.perf_counter() - t0)
        on_disk = path.stat().st_size
    t = float(np.median(times))
    print(f"paper centre scene, half-way through its {scene.excitation.duration_s:g} s sweep: "
          f"{size / 1e6:.1f} MB of state, {on_disk / 1e6:.1f} MB on disk")
    print(f"write (temp + fsync + rename): median {t:.3f} s, max {max(times):.3f} s over {repeat}")
    for every in (CHECKPOINT_EVERY_S, 60.0, 10.0, 3.0):
        print(f"  overhead every {every:g} s: {100 * t / every:.2f} %")


def bench_run():
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "coupling"))
    from test_checkpoint_resume import SCENE

    scene = scene_from_dict(SCENE)
    with tempfile.TemporaryDirectory() as tmp:
        simulate_l2(scene, progress=False)  # kernels loaded, caches warm
        for label, kw in (("none", {}), ("every chunk", dict(checkpoint=Path(tmp) / "c.npz", checkpoint_every_chunks=1))):
            c0, w0 = time.process_time(), time.perf_counter()
            simulate_l2(scene, progress=False, **kw)
            print(f"{label:12s} wall {time.perf_counter() - w0:7.2f} s  cpu {time.process_time() - c0:7.2f} s")


def bench_kernel():
    from hcdamp.dem.coupling import _coupled_kernel
    from hcdamp.dem.coupling.excitation import base_acceleration
    from hcdamp.dem.coupling.transient import run_steps

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "coupling"))
    from test_checkpoint_resume import SCENE

    scene = scene_from_dict(SCENE)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.npz"
        simulate_l2(scene, checkpoint=path, progress=False, stop_after_chunks=3)
        state = dict(np.load(path))
    sps, dt = scene.steps_per_sample, scene.dt
    n_settle, _ = run_steps(scene)
    chunk = sps * CHUNK_SAMPLES
    block = max(b for b in range(1, 9) if sps % b == 0)
    step0 = 3 * chunk
    a_mid = base_acceleration(scene.excitation, (np.arange(step0, step0 + chunk) + 0.5 - n_settle) * dt)
    scale = cell_layout(scene)["scale"]

    def once():
        s = {k: v.copy() for k, v in state.items()}
        dem = [s[f"dem_{i}"] for i in range(9)]
        out_qd, out_vb = np.zeros((CHUNK_SAMPLES, s["q"].size)), np.zeros(CHUNK_SAMPLES)
        t0 = time.process_time()
        _coupled_kernel.coupled_chunk(chunk, step0, sps, block, s["A"], s["B"], s["gamma"], s["rows"], scale, a_mid,
                                      s["q"], s["qd"], s["base"], s["g_dem"], *dem[:7], dem[7], dt, dem[8],
                                      out_qd, out_vb)
        return time.process_time() - t0

    once()
    times = [once() for _ in range(5)]
    print(f"{_coupled_kernel.__file__}: one chunk ({chunk} steps, {scale.size} cells) median CPU "
          f"{np.median(times):.4f} s over 5")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("write", "run", "kernel"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--folder", default=None, help="folder for the checkpoint (default: the system's temp)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.what == "write":
        bench_write(args.repeat, args.folder)
    elif args.what == "run":
        bench_run()
    else:
        bench_kernel()


if __name__ == "__main__":
    main()
