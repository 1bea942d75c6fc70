"""EMS speed: 4 modes on the 112x104 plate (34k DOFs), ours vs four independent scipy spsolve calls.

Run by hand:  /work/venv/bin/python tests/bench/bench_expansion.py [--mesh 112x104] [--repeats 3]

Both sides solve the same reduced systems (the sensor constraint eliminated once,
expansion.constraint): the peer calls ``scipy.sparse.linalg.spsolve`` per mode (default
SuperLU, COLAMD ordering, one right-hand side); ours is ``expansion.ems.ems`` (symmetric-mode
SuperLU with one minimum-degree ordering reused across modes; optionally the full n x 13 transfer
matrix per mode, which the diagnostics need, timed separately).  Elimination time is reported
separately and counted on our side.
"""

import argparse
import statistics
import time

import numpy as np
import scipy.sparse.linalg as sla

from data import load_sensors
from dem.plate import build_plate, solve_modes
from expansion.constraint import eliminate
from expansion.ems import ems
from expansion.sensors import map_sensors


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default="112x104")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    plate = build_plate(mesh=a.mesh)
    fe = plate.fe
    L, W = plate.props.length_m, plate.props.width_m
    sm = map_sensors(fe.dofs, load_sensors(), outline=(-L / 2, L / 2, -W / 2, W / 2))
    modes = solve_modes(plate, count=12)
    idx = [list(modes.label.values).index(t) for t in ("(1,1)", "(3,1)", "(1,3)", "(3,3)")]
    f = modes.frequency.values[idx]
    phi_m = (sm.C @ modes.shape.values[idx].T).T
    t_el, t_ours, t_diag, t_peer, err = [], [], [], [], []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        el = eliminate(fe.K, fe.M, sm.C)
        t1 = time.perf_counter()
        shapes, _ = ems(el, f, phi_m, transfers=False)
        t2 = time.perf_counter()
        ems(el, f, phi_m, transfers=True)
        t_diag.append(time.perf_counter() - t2 + t1 - t0)
        t2 = time.perf_counter()
        peer = []
        for fi, pm in zip(f, phi_m):
            w2 = (2 * np.pi * fi) ** 2
            psi = sla.spsolve((el.K_r - w2 * el.M_r).tocsc(), -(el.K_g - w2 * el.M_g) @ pm)
            peer.append(el.Q @ psi + el.G @ pm)
        t3 = time.perf_counter()
        t_el.append(t1 - t0)
        t_ours.append(t2 - t0)
        t_peer.append(t3 - t2)
        err.append(max(np.linalg.norm(s - p) / np.linalg.norm(p) for s, p in zip(shapes, peer)))
    med = statistics.median
    print(f"mesh {a.mesh}: {fe.K.shape[0]} DOFs, 13 sensors ({sm.interpolation}), modes {np.round(f, 1).tolist()} Hz")
    print(f"elimination            median {med(t_el):.3f} s  runs {np.round(t_el, 3).tolist()}")
    print(f"ours (elim + 4 modes)  median {med(t_ours):.3f} s  runs {np.round(t_ours, 3).tolist()}")
    print(f"ours + transfer matrices (n x 13, for the noise gain)  median {med(t_diag):.3f} s  "
          f"runs {np.round(t_diag, 3).tolist()}  ratio peer/this {med(t_peer) / med(t_diag):.2f}x")
    print(f"peer (4 x spsolve)     median {med(t_peer):.3f} s  runs {np.round(t_peer, 3).tolist()}")
    print(f"speed-up peer/ours     {med(t_peer) / med(t_ours):.2f}x   (per-run ratios "
          f"{np.round(np.array(t_peer) / np.array(t_ours), 2).tolist()})")
    print(f"max relative difference of the expanded shapes: {max(err):.2e}")


if __name__ == "__main__":
    main()
