"""L1 against L2 at stepped-sine dwells around mode 1 (the centre patch, 75% fill).

L2 (the coupled transient, the paper's method) is the reference: its steady-state
first-harmonic transmissibility at sensor 1Z, fitted over the second half of each dwell,
beside L1 (harmonic balance with the shipped map) and L0 (rigid particle mass) at the same
frequencies and the same base amplitude.  This measures L1's assumptions together
(describing function of a settled bed, vertical motion only, single harmonic, 4 x 4 points
per patch vs N_rep cells).  Run by hand:

    python tests/bench/bench_surrogate_l2.py [N_REP] [DWELL_S]
"""

import json
import os
import sys
import tempfile
import time
import warnings

import numpy as np

from hcdamp.dem.coupling import harmonic
from hcdamp.dem.coupling.lumped import simulate_l0
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.dem.coupling.transient import simulate_l2

FREQS = [130.0, 145.0, 152.0, 158.0, 165.0, 175.0]


def first_harmonic(x, t, f):
    """Complex amplitude of the component at `f` (least squares on sin, cos and a constant)."""
    w = 2 * np.pi * f
    A = np.stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)], axis=1)
    c = np.linalg.lstsq(A, x, rcond=None)[0]
    return c[0] - 1j * c[1]


def main(n_rep=16, dwell=0.12):
    d = {
        "plate": {"mesh": "28x26"},
        "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": n_rep}],
        "particles": {"contact": "coulomb", "settle_s": 0.02},
        "excitation": {"kind": "stepped-sine", "amplitude_g": 0.5, "frequencies_hz": FREQS, "dwell_s": dwell},
    }
    scene = scene_from_dict(d)
    t0 = time.process_time()
    rec = simulate_l2(scene, progress=False)
    l2_cpu = time.process_time() - t0
    t = rec.time.values if "time" in rec.coords else np.arange(rec.sizes["time"]) / rec.attrs["fs"]
    x1, xb = rec.accel.sel(channel="1Z").values.astype(float), rec.accel.sel(channel="base").values.astype(float)
    n = t.size // len(FREQS)
    l2 = []
    for k, f in enumerate(FREQS):
        sl = slice(k * n + n // 2, (k + 1) * n)
        l2.append(first_harmonic(x1[sl], t[sl], f) / first_harmonic(xb[sl], t[sl], f))
    t0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol, eq = harmonic.solve_scene(scene)
    l1_cpu = time.process_time() - t0
    l1 = sol.frf.sel(response="1Z").values[:, 0]
    _, frf0 = simulate_l0(scene)
    l0 = np.array([complex(frf0.frf.sel(response="1Z").sel(frequency=f, method="nearest").values.ravel()[0])
                   for f in FREQS])
    rows = [{"frequency_hz": f, "L2_abs": abs(a), "L1_abs": abs(b), "L0_abs": abs(c),
             "L1_vs_L2": abs(b) / abs(a) - 1, "L2_phase_deg": float(np.angle(a, deg=True)),
             "L1_phase_deg": float(np.angle(b, deg=True)), "L1_cell_g_max": float(sol.cell_accel.values[i].max())}
            for i, (f, a, b, c) in enumerate(zip(FREQS, l2, l1, l0))]
    out = {"n_rep": n_rep, "dwell_s": dwell, "l2_cpu_s": l2_cpu, "l1_cpu_s": l1_cpu,
           "l2_particle_steps_per_s": rec.attrs.get("particle_steps_per_s"),
           "l1_mode1": {"frequency_hz": float(eq.frequency[0]), "damping_ratio": float(eq.damping_ratio[0])},
           "rows": rows}
    print(json.dumps(out, indent=1))
    with open(os.path.join(tempfile.gettempdir(), "bench_surrogate_l2.json"), "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    os.environ.setdefault("HCDAMP_CACHE", tempfile.mkdtemp())
    args = [float(a) for a in sys.argv[1:]]
    main(int(args[0]) if args else 16, args[1] if len(args) > 1 else 0.12)
