"""Why L1 and reduced L2 disagree on mode (3,1) at 75% centre fill (issue 7).

Stepped-sine L2 (the coupled transient, N_rep representative cells) at dwell frequencies
across the (3,1) resonance, beside L1 (harmonic balance, shipped map) and L0 at the same lines:
first-harmonic transmissibility 1Z/base (magnitude, phase) fitted over the second half of
each dwell (steady-state check: third vs fourth quarter), the cell acceleration amplitude L1
assigns to its patch points vs the 1Z amplitude L2 records at the patch centre, and the
particle mass each level puts on each mode (sum of scale * m_cell * phi^2 over the
representative cells / patch points) against the uniform-patch integral.  Run by hand:

    /work/venv/bin/python tests/bench/bench_l1_l2.py N_REP DWELL_S F1,F2,...   [OUT.json]
"""

import json
import os
import sys
import tempfile
import time
import warnings

import numpy as np

from data import atomic
from dem.coupling import harmonic
from dem.coupling.lumped import simulate_l0
from dem.coupling.modal import modal_plate, point_rows
from dem.coupling.scene import scene_from_dict
from dem.coupling.transient import cell_layout, simulate_l2


def first_harmonic(x, t, f):
    """Complex amplitude of the component at `f` (least squares on cos, sin and a constant)."""
    w = 2 * np.pi * f
    A = np.stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)], axis=1)
    c = np.linalg.lstsq(A, x, rcond=None)[0]
    return c[0] - 1j * c[1]


def modal_participation(scene, n_rep):
    """Particle mass on each excited mode: sum(m_i phi_i^2) / sum(m) for L2 cells, L1 points, a fine grid."""
    plate, modes = modal_plate(scene)
    labels = [str(l) for l in modes.label.values] if "label" in modes else None
    p = scene.patches[0]
    x0, x1, y0, y1 = p.bounds()
    lay = cell_layout(scene)
    pts = harmonic.patch_points(scene.patches)
    g = (np.arange(40) + 0.5) / 40
    X, Y = np.meshgrid(x0 + g * (x1 - x0), y0 + g * (y1 - y0))
    centre = point_rows(plate, modes, np.array([p.centre[0]]), np.array([p.centre[1]]))[0, 0]
    out = {}
    for name, (x, y) in {"L2_cells": (lay["x"], lay["y"]), "L1_points": (pts.x.values, pts.y.values),
                         "uniform_40x40": (X.ravel(), Y.ravel())}.items():
        w = point_rows(plate, modes, np.asarray(x), np.asarray(y))[:, 0, :]  # (points, modes)
        out[name] = np.mean((w / centre) ** 2, axis=0)  # mean phi^2 normalised by the centre value
    return labels, out, modes


def main(n_rep, dwell, freqs, out_path):
    d = {
        "plate": {"mesh": "28x26"},
        "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": n_rep}],
        "particles": {"contact": "coulomb", "settle_s": 0.02},
        "excitation": {"kind": "stepped-sine", "amplitude_g": 0.5, "frequencies_hz": freqs, "dwell_s": dwell},
    }
    scene = scene_from_dict(d)
    labels, part, modes = modal_participation(scene, n_rep)
    t0 = time.process_time()
    rec = simulate_l2(scene, progress=False)
    l2_cpu = time.process_time() - t0
    atomic.write_netcdf(rec, out_path.replace(".json", ".nc"))
    t = rec.time.values if "time" in rec.coords else np.arange(rec.sizes["time"]) / rec.attrs["fs"]
    x1 = rec.accel.sel(channel="1Z").values.astype(float)
    xb = rec.accel.sel(channel="base").values.astype(float)
    n = t.size // len(freqs)
    l2, settle = [], []
    for k, f in enumerate(freqs):
        s = k * n
        h = lambda a, b: first_harmonic(x1[s + a:s + b], t[s + a:s + b], f) / first_harmonic(
            xb[s + a:s + b], t[s + a:s + b], f)
        l2.append(h(n // 2, n))
        settle.append(abs(h(3 * n // 4, n)) / abs(h(n // 2, 3 * n // 4)) - 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol, eq = harmonic.solve_scene(scene)
    l1 = sol.frf.sel(response="1Z").values[:, 0]
    _, frf0 = simulate_l0(scene)
    l0 = np.array([complex(frf0.frf.sel(response="1Z").sel(frequency=f, method="nearest").values.ravel()[0])
                   for f in freqs])
    ca = sol.cell_accel.values  # (frequency, point) g
    rows = [{"frequency_hz": f, "L2_abs": abs(a), "L1_abs": abs(b), "L0_abs": abs(c),
             "L1_vs_L2": abs(b) / abs(a) - 1, "L2_phase_deg": float(np.angle(a, deg=True)),
             "L1_phase_deg": float(np.angle(b, deg=True)), "L2_settle_q4_vs_q3": float(settle[i]),
             "L2_1Z_g": 0.5 * abs(a), "L1_1Z_g": 0.5 * abs(b),
             "L1_cell_g_max": float(ca[i].max()), "L1_cell_g_min": float(ca[i].min())}
            for i, (f, a, b, c) in enumerate(zip(freqs, l2, l1, l0))]
    out = {"n_rep": n_rep, "dwell_s": dwell, "l2_cpu_s": l2_cpu,
           "l1_modes": {"label": [str(v) for v in eq.label.values] if "label" in eq else None,
                        "frequency_hz": eq.frequency.values.tolist(),
                        "damping_ratio": eq.damping_ratio.values.tolist()},
           "mode_labels": labels, "mean_phi2_over_centre": {k: v[:12].tolist() for k, v in part.items()},
           "rows": rows}
    print(json.dumps(out, indent=1))
    with open(out_path, "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    os.environ.setdefault("HCDAMP_CACHE", tempfile.mkdtemp())
    n_rep, dwell = int(sys.argv[1]), float(sys.argv[2])
    freqs = [float(v) for v in sys.argv[3].split(",")]
    main(n_rep, dwell, freqs, sys.argv[4] if len(sys.argv) > 4 else os.path.join(tempfile.gettempdir(), "l1l2.json"))
