"""Why L1 and reduced L2 disagree on mode (3,1) at 75% centre fill (issue 7).

Stepped-sine L2 (the coupled transient, N_rep representative cells) at dwell frequencies
across the (3,1) resonance, beside L1 (harmonic balance, shipped map) and L0 at the same lines:
first-harmonic transmissibility 1Z/base (magnitude, phase) fitted over the second half of
each dwell (steady-state check: third vs fourth quarter), the cell acceleration amplitude L1
assigns to its patch points vs the 1Z amplitude L2 records at the patch centre, and the
particle mass each level puts on each mode (sum of scale * m_cell * phi^2 over the
representative cells / patch points) against the uniform-patch integral.  Both levels'
transmissibilities are reduced by the SAME estimator (`sdof_fit`: one mode + a complex constant,
least squares on the complex points), because LSCF / half-power refuse or return spurious poles on
this broad, overlapping hump for L1's noise-free FRF as well.

The second form re-analyses a written L2 sweep recording (e.g. the 400-640 Hz, 1.2 s `m23w` of
BENCHMARKS.md (coupling)) beside L1 on the same lines: 1Z FRF, the same fit, the antisymmetric (x*y)
sensor combination that isolates the (2,2) mode (which a symmetric patch cannot excite), and the
sweep-rate check (a linear SDOF driven by the recording's own base signal).  Run by hand:

    python tests/bench/bench_l1_l2.py N_REP DWELL_S F1,F2,...   [OUT.json]
    python tests/bench/bench_l1_l2.py swept RECORDING.nc F0 F1 DURATION_S \
        [FIT_LO FIT_HI F_GUESS EMA_LO EMA_HI]
"""

import json
import os
import sys
import tempfile
import time
import warnings

import numpy as np
import xarray as xr
from scipy.signal import lsim

from hcdamp.data import atomic, load_sensors
from hcdamp.ema.frf import estimate_frf
from hcdamp.ema.modal import identify
from hcdamp.dem.coupling import harmonic
from hcdamp.dem.coupling.lumped import simulate_l0
from hcdamp.dem.coupling.modal import modal_plate, point_rows
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.dem.coupling.transient import cell_layout, simulate_l2
from hcdamp.validation.studies.simulator_tradeoff import first_harmonic, sdof_fit


def _scene(n_rep, excitation):
    return scene_from_dict({"plate": {"mesh": "28x26"},
                            "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": n_rep}],
                            "particles": {"contact": "coulomb", "settle_s": 0.02}, "excitation": excitation})


def swept(path, f0, f1, duration, fit_band=(470.0, 550.0), guess_hz=515.0, ema_band=(440.0, 560.0)):
    """Re-analyse an L2 sweep recording beside L1 (see the module docstring); prints JSON."""
    rec = xr.load_dataset(path, engine="h5netcdf")
    frf = estimate_frf(rec, reference="base", resolution=2.0, band=(f0, f1))
    f = frf.frequency.values
    resp = [str(r) for r in frf.response.values]
    F2 = frf.frf.values.reshape(f.size, len(resp), -1)[:, :, 0]
    scene = _scene(8, {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": f0, "f1_hz": f1, "duration_s": duration})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol, eq = harmonic.solve_scene(scene, frequency_hz=list(f))
    F1 = np.stack([sol.frf.sel(response=r).values[:, 0] for r in resp], axis=1)
    i1 = resp.index("1Z")
    sel = (f >= fit_band[0]) & (f <= fit_band[1])
    fits = {lvl: dict(zip(("fn_hz", "zeta", "zeta_sigma", "rms"), sdof_fit(f[sel], F[sel, i1], guess_hz)))
            for lvl, F in (("L2_swept", F2), ("L1", F1))}
    sen = load_sensors()
    ch = [str(c) for c in sen.channel.values]
    w = np.array([np.sign(round(float(sen.x.values[ch.index(r)]), 3)) * np.sign(round(float(sen.y.values[ch.index(r)]), 3))
                  for r in resp])
    anti2, anti1 = np.abs(F2 @ w) / np.abs(w).sum(), np.abs(F1 @ w) / np.abs(w).sum()
    ema = {}
    for name, F in (("L2_swept", frf), ("L1", sol)):
        for m in ("lscf", "half-power", "circle"):
            try:
                r = identify(F, method=m, band=ema_band)
                ema[f"{name}_{m}"] = [[float(a), float(b)] for a, b in zip(r.frequency.values, r.damping_ratio.values)]
            except Exception as e:  # the EMA refusal is itself the result reported
                ema[f"{name}_{m}"] = f"refused: {e}"
    t = np.arange(rec.sizes["time"]) / float(rec.attrs["fs"])
    base = rec.accel.sel(channel="base").values.astype(float)
    sweep_check = []
    for zeta in (0.126, 0.022):
        wn = 2 * np.pi * guess_hz
        y = lsim(([2 * zeta * wn, wn ** 2], [1, 2 * zeta * wn, wn ** 2]), base, t)[1]
        r = rec.sel(channel=["1Z", "base"]).copy(deep=True)
        r["accel"].loc[dict(channel="1Z")] = y
        g = estimate_frf(r, reference="base", resolution=2.0, band=(f0, f1))
        m = identify(g, method="lscf", band=ema_band)
        sweep_check.append({"zeta_true": zeta, "rate_hz_s": (f1 - f0) / duration, "zeta_f_squared": (zeta * guess_hz) ** 2,
                            "lscf": [[float(a), float(b)] for a, b in zip(m.frequency.values, m.damping_ratio.values)]})
    rows = [{"frequency_hz": float(f[k]), "L2_abs": float(abs(F2[k, i1])), "L1_abs": float(abs(F1[k, i1])),
             "L2_phase_deg": float(np.angle(F2[k, i1], deg=True)), "L1_phase_deg": float(np.angle(F1[k, i1], deg=True)),
             "L2_antisym_xy": float(anti2[k]), "L1_antisym_xy": float(anti1[k])} for k in range(0, f.size, 4)]
    print(json.dumps({"recording": path, "fit_band_hz": fit_band, "fits_1Z": fits, "ema_band_hz": ema_band, "ema": ema,
                      "antisym_peak_L2": [float(f[anti2.argmax()]), float(anti2.max())], "sweep_check": sweep_check,
                      "rows": rows}, indent=1))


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
    scene = _scene(n_rep, {"kind": "stepped-sine", "amplitude_g": 0.5, "frequencies_hz": freqs, "dwell_s": dwell})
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
    f = np.asarray(freqs)
    fits = {lvl: dict(zip(("fn_hz", "zeta", "zeta_sigma", "rms"), sdof_fit(f, np.asarray(T), 515.0)))
            for lvl, T in (("L2", l2), ("L1", l1))}
    out = {"n_rep": n_rep, "dwell_s": dwell, "l2_cpu_s": l2_cpu, "sdof_fit_1Z": fits,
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
    if sys.argv[1] == "swept":
        a = [float(v) for v in sys.argv[3:]]
        swept(sys.argv[2], *a[:3], *([(a[3], a[4]), a[5], (a[6], a[7])] if len(a) > 3 else []))
        sys.exit(0)
    n_rep, dwell = int(sys.argv[1]), float(sys.argv[2])
    freqs = [float(v) for v in sys.argv[3].split(",")]
    main(n_rep, dwell, freqs, sys.argv[4] if len(sys.argv) > 4 else os.path.join(tempfile.gettempdir(), "l1l2.json"))
