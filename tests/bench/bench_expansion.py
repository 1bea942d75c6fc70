"""EMS speed: 4 modes on the 112x104 plate (34k DOFs), ours vs four independent scipy spsolve calls.

Run by hand:  python tests/bench/bench_expansion.py [--mesh 112x104] [--repeats 5]

Contenders, each timed in process CPU time (``time.process_time``; SuperLU is single-threaded),
after one untimed warm-up of every contender, interleaved in a fresh random order in every
repeat, medians over the repeats:

* ``ems alone``: elimination of the sensor constraint (:func:`hcdamp.expansion.constraint.eliminate`)
  + :func:`hcdamp.expansion.ems.ems` with ``transfers=False`` (the expanded shapes only);
* ``ems as expand runs it``: elimination + ``ems(..., transfers=True)`` (each mode's full
  n x 13 transfer matrix) + :func:`hcdamp.expansion.diagnostics.noise_gain` per mode -- the EMS part
  of :func:`hcdamp.expansion.expand.expand`;
* ``peer``: four ``scipy.sparse.linalg.spsolve`` calls (default SuperLU, COLAMD, one
  right-hand side) on the same reduced systems, with the same back-substitution
  ``Q psi + G phi_m`` (the elimination is given to it for free);
* ``expand(method="ems")`` as a whole (pinned spectrum for the gap included), timed once after
  the repeats, for information.
"""

import argparse
import statistics
import time

import numpy as np
import scipy.sparse.linalg as sla

from hcdamp.data import load_sensors
from hcdamp.dem.plate import build_plate, solve_modes
from hcdamp.expansion import diagnostics as dg
from hcdamp.expansion.constraint import eliminate
from hcdamp.expansion.ems import ems
from hcdamp.expansion.expand import expand
from hcdamp.expansion.measured import measured_modes
from hcdamp.expansion.sensors import map_sensors


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default="112x104")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    plate = build_plate(mesh=a.mesh)
    fe = plate.fe
    L, W = plate.props.length_m, plate.props.width_m
    sm = map_sensors(fe.dofs, load_sensors(), outline=(-L / 2, L / 2, -W / 2, W / 2))
    modes = solve_modes(plate, count=12)
    idx = [list(modes.label.values).index(t) for t in ("(1,1)", "(3,1)", "(1,3)", "(3,3)")]
    f = modes.frequency.values[idx]
    phi_m = (sm.C @ modes.shape.values[idx].T).T
    md = measured_modes(f, phi_m, sm.channels)
    el0 = eliminate(fe.K, fe.M, sm.C)
    m_total = dg.total_mass(fe)
    out = {}

    def ems_alone():
        el = eliminate(fe.K, fe.M, sm.C)
        out["ours"] = ems(el, f, phi_m, transfers=False)[0]

    def ems_expand():
        el = eliminate(fe.K, fe.M, sm.C)
        shapes, Ts = ems(el, f, phi_m, transfers=True)
        out["gains"] = [dg.noise_gain(T, fe.M, m_total) for T in Ts]
        out["ours_t"] = shapes

    def peer():
        res = []
        for fi, pm in zip(f, phi_m):
            w2 = (2 * np.pi * fi) ** 2
            psi = sla.spsolve((el0.K_r - w2 * el0.M_r).tocsc(), -(el0.K_g - w2 * el0.M_g) @ pm)
            res.append(el0.Q @ psi + el0.G @ pm)
        out["peer"] = np.array(res)

    def whole_expand():
        out["expand"] = expand(fe, sm, md, method="ems")

    contenders = {"ems alone": ems_alone, "ems as expand runs it": ems_expand, "peer 4 x spsolve": peer}
    for fn in contenders.values():  # warm-up
        fn()
    whole_expand()
    times = {k: [] for k in contenders}
    rng = np.random.default_rng(a.seed)
    for _ in range(a.repeats):
        for k in rng.permutation(list(contenders)):
            t = time.process_time()
            contenders[k]()
            times[k].append(time.process_time() - t)
    t = time.process_time()
    whole_expand()
    t_whole = time.process_time() - t
    med = {k: statistics.median(v) for k, v in times.items()}
    err = max(np.linalg.norm(s - p) / np.linalg.norm(p) for s, p in zip(out["ours"], out["peer"]))
    err_t = max(np.linalg.norm(s - p) / np.linalg.norm(p) for s, p in zip(out["ours_t"], out["peer"]))
    print(f"mesh {a.mesh}: {fe.K.shape[0]} DOFs, 13 sensors ({sm.interpolation}), modes {np.round(f, 1).tolist()} Hz; "
          f"process CPU time, {a.repeats} interleaved repeats in random order after a warm-up")
    print("| contender | median CPU s | runs (s) | speed-up vs 4 x spsolve |")
    print("|---|---|---|---|")
    for k, v in times.items():
        print(f"| {k} | {med[k]:.3f} | {', '.join(f'{x:.2f}' for x in v)} | {med['peer 4 x spsolve'] / med[k]:.2f}x |")
    print(f'| expand(method="ems") whole, pinned spectrum included (one run) | {t_whole:.3f} | | '
          f'{med["peer 4 x spsolve"] / t_whole:.2f}x |')
    print(f"per-repeat ratios peer / ems alone: {np.round(np.array(times['peer 4 x spsolve']) / times['ems alone'], 2).tolist()}")
    print(f"per-repeat ratios peer / ems as expand runs it: "
          f"{np.round(np.array(times['peer 4 x spsolve']) / times['ems as expand runs it'], 2).tolist()}")
    print(f"max relative difference of the expanded shapes vs spsolve: {err:.2e} (alone), {err_t:.2e} (with transfers); "
          f"noise gains {np.round(out['gains'], 3).tolist()} (expand: {np.round(out['expand'].noise_gain.values, 3).tolist()})")


if __name__ == "__main__":
    main()
