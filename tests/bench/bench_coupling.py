"""Coupling overhead of L2: the coupled plate-DEM loop vs the bare cell engine, side by side.

Both advance the SAME settled ensemble of 100 cells x 27 particles (75% fill) for the
same number of steps, on one thread (the coupled loop is serial by design; the bare
engine's ``run_prescribed`` is parallel over cells, so it is also timed on 2 threads for
context).  "rest": walls at rest / base amplitude 1e-6 g on the plate pre-deflected by the
particles' weight (identical DEM work; the difference is the pure coupling cost: 30
modes, wall kinematics, consistent loads).
"driven": bare cells under a prescribed 160 Hz, 2 g motion; coupled cells on the plate
under a 0.5 g, 160 Hz base sine (comparable bed activity, not identical).

Run:  NUMBA_NUM_THREADS=2 python tests/bench/bench_coupling.py
"""

import os
import statistics
import time

import numpy as np
import numba

from hcdamp.dem.coupling._coupled_kernel import coupled_chunk
from hcdamp.dem.coupling.excitation import base_acceleration
from hcdamp.dem.coupling.modal import modal_plate, point_rows, propagator
from hcdamp.dem.coupling.scene import G, contact_model, impact_speed_estimate, scene_from_dict
from hcdamp.dem.coupling.transient import MAX_BLOCK, cell_layout, predeflect
from hcdamp.dem.particles.engine import CellEnsemble

STEPS = 4000
REPEATS = 5


def _scene(amplitude_g):
    return scene_from_dict({
        "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 100}],
        "excitation": {"kind": "stepped-sine", "frequencies_hz": [160.0], "dwell_s": 1.0, "amplitude_g": amplitude_g},
        "modes": {"max_frequency_hz": 2000.0},
    })


def main():
    scene = _scene(0.5)
    plate, modes = modal_plate(scene)
    layout = cell_layout(scene)
    ens0 = CellEnsemble(layout["particles"], contact=contact_model(scene, scene.patches[0]), dt=scene.dt,
                        impact_speed=impact_speed_estimate(scene), gravity=G)
    ens0.settle(max_time=0.05)
    nm = modes.sizes["mode"]
    A, B = propagator(modes.omega.values, modes.damping_ratio.values, scene.dt)
    rows = np.ascontiguousarray(point_rows(plate, modes, layout["x"], layout["y"]))
    gamma = np.ascontiguousarray(modes.participation.values)
    psteps = ens0.particle_steps * STEPS
    t = (np.arange(STEPS) + 0.5) * scene.dt

    def bare(kind):
        ens = ens0.copy()
        w = 2 * np.pi * 160.0
        amp = (2.0 * G / w**2) if kind == "driven" else 0.0
        tt = (np.arange(STEPS) + 1) * scene.dt
        series = np.zeros((STEPS, 6))
        series[:, 0] = amp * np.sin(w * tt)
        series[:, 3] = amp * w * np.cos(w * (tt - scene.dt / 2))
        t0 = time.perf_counter()
        ens.run_prescribed(series)
        return time.perf_counter() - t0

    def coupled(kind):
        ens = ens0.copy()
        exc = _scene(0.5 if kind == "driven" else 1e-6).excitation
        a_mid = base_acceleration(exc, t)
        q, g_dem = predeflect(ens, rows, layout["scale"], modes.omega.values)
        qd, base = np.zeros(nm), np.zeros(2)
        out_qd, out_vb = np.zeros((STEPS // scene.steps_per_sample + 2, nm)), np.zeros(STEPS // scene.steps_per_sample + 2)
        arr = ens.arrays()
        t0 = time.perf_counter()
        coupled_chunk(STEPS, 0, scene.steps_per_sample, MAX_BLOCK, A, B, gamma, rows, layout["scale"], a_mid, q, qd, base, g_dem,
                      *arr[:8], scene.dt, arr[8], out_qd, out_vb)
        return time.perf_counter() - t0

    bare("rest")
    coupled("rest")  # compile / warm up
    print(f"cells 100 x 27 particles, {nm} modes, {STEPS} steps, dt {scene.dt:.4g} s, repeats {REPEATS}")
    print("| case | bare engine (1 thread) Mp-steps/s | coupled L2 (1 thread) Mp-steps/s | ratio | bare engine (2 threads) |")
    print("|---|---|---|---|---|")
    for kind in ("rest", "driven"):
        numba.set_num_threads(1)
        tb, tc = [], []
        for _ in range(REPEATS):  # interleaved, so load changes hit both alike
            tb.append(bare(kind))
            tc.append(coupled(kind))
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        t2 = statistics.median(bare(kind) for _ in range(REPEATS))
        b, c = psteps / statistics.median(tb) / 1e6, psteps / statistics.median(tc) / 1e6
        print(f"| {kind} | {b:.2f} | {c:.2f} | {c / b:.3f} | {psteps / t2 / 1e6:.2f} |")


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "2")
    main()
