"""Threshold study for the expansion diagnostics: when does EMS (and static) go wrong?

Run by hand:  /work/venv/bin/python tests/bench/bench_expansion_thresholds.py [--mesh 56x52] [--layouts 30]

Truth: the built-in plate perturbed from nominal (G_xz -15%, G_yz +10%, densities +5%);
"measured" = truth shapes of (1,1), (3,1), (1,3), (3,3) at 13 off-node sensors + 2% noise
(of each shape's largest reading), at the truth frequencies.  Expansion on the nominal
model.  For each layout (default, grid, seeded random) and mode: EMS full-field MAC
(mass-weighted) against the truth, noise gain, pinned gap; static MAC vs f / f_pinned,1;
auto's MAC.  Prints the table rows and the separation the thresholds rest on.
"""

import argparse

import numpy as np

from data import load_plate, load_sensors
from dem.plate import build_plate, solve_modes
from expansion.correlate import mac
from expansion.diagnostics import MAX_NOISE_GAIN, MIN_PINNED_GAP
from expansion.expand import expand
from expansion.femodes import fe_modes
from expansion.measured import measured_modes
from expansion.sensors import map_sensors
import xarray as xr

TARGETS = ("(1,1)", "(3,1)", "(1,3)", "(3,3)")


def layouts(n_random):
    d = load_sensors()
    out = {"default": np.column_stack([d.x.values, d.y.values])}
    gx, gy = np.meshgrid([-0.5, -0.17, 0.17, 0.5], [-0.4, 0.0, 0.4])
    out["grid"] = np.vstack([np.column_stack([gx.ravel(), gy.ravel()]), [[0.02, 0.03]]])
    rng = np.random.default_rng(2026)
    for k in range(n_random):
        out[f"random{k}"] = rng.uniform([-0.62, -0.57], [0.62, 0.57], size=(13, 2))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default="56x52")
    ap.add_argument("--layouts", type=int, default=30)
    a = ap.parse_args()
    p0 = load_plate()
    nominal = build_plate(mesh=a.mesh)
    truth = build_plate(props=load_plate(gxz_pa=0.85 * p0.gxz_pa, gyz_pa=1.10 * p0.gyz_pa,
                                         face_density_kg_m3=1.05 * p0.face_density_kg_m3,
                                         core_density_kg_m3=1.05 * p0.core_density_kg_m3), mesh=a.mesh)
    tm = solve_modes(truth, 12)
    idx = [list(tm.label.values).index(t) for t in TARGETS]
    ft, St = tm.frequency.values[idx], tm.shape.values[idx]
    L, W = p0.length_m, p0.width_m
    outline = (-L / 2, L / 2, -W / 2, W / 2)
    fe = fe_modes(nominal.fe, fmax_hz=2.0 * ft.max())
    rows = []
    print(f"mesh {a.mesh}, truth frequencies {np.round(ft, 1).tolist()} Hz")
    print("layout,mode,ems_mac,noise_gain,gap,auto_method,auto_mac,static_mac,f_over_fp1")
    for k, (name, xy) in enumerate(layouts(a.layouts).items()):
        sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(13)], "x": ("channel", xy[:, 0]),
                                  "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * 13)})
        sm = map_sensors(nominal.fe.dofs, sens, outline=outline)
        phi = (sm.C @ St.T).T
        rng = np.random.default_rng(100 + k)
        phi = phi + 0.02 * np.abs(phi).max(axis=1, keepdims=True) * rng.standard_normal(phi.shape)
        md = measured_modes(ft, phi, sm.channels)
        r = {m: expand(nominal.fe, sm, md, method=m, fe=fe) for m in ("ems", "auto", "static")}
        fp1 = r["ems"].pinned_frequency.values[r["ems"].pinned_coupled.values][0]
        for i, t in enumerate(TARGETS):
            macs = {m: float(mac(r[m].shape.values[i], St[i], truth.fe.M)[0, 0]) for m in r}
            row = (name, t, macs["ems"], float(r["ems"].noise_gain.values[i]), float(r["ems"].gap.values[i]),
                   str(r["auto"].method_used.values[i]), macs["auto"], macs["static"], float(ft[i] / fp1))
            rows.append(row)
            print(",".join(f"{v:.4f}" if isinstance(v, float) else str(v) for v in row))
    ems_mac = np.array([r[2] for r in rows])
    gain = np.array([r[3] for r in rows])
    gap = np.abs(np.array([r[4] for r in rows]))
    bad = ems_mac < 0.9
    flagged = (gain > MAX_NOISE_GAIN) | (gap < MIN_PINNED_GAP)
    print(f"\ncases {len(rows)}; EMS MAC < 0.9: {bad.sum()}; flagged by gain > {MAX_NOISE_GAIN} or |gap| < "
          f"{MIN_PINNED_GAP}: {flagged.sum()}; bad and unflagged: {(bad & ~flagged).sum()}; "
          f"good (MAC >= 0.97) but flagged: {((ems_mac >= 0.97) & flagged).sum()}")
    print(f"largest noise gain with EMS MAC >= 0.97: {gain[ems_mac >= 0.97].max():.3g}; "
          f"smallest noise gain with MAC < 0.9: {gain[bad].min() if bad.any() else float('nan'):.3g}")
    print(f"smallest |gap| with EMS MAC >= 0.97: {gap[ems_mac >= 0.97].min():.3g}; "
          f"largest |gap| with MAC < 0.9: {gap[bad].max() if bad.any() else float('nan'):.3g}")
    auto_mac = np.array([r[6] for r in rows])
    print(f"auto: min MAC {auto_mac.min():.4f}, cases below 0.97: {(auto_mac < 0.97).sum()}; "
          f"methods {dict(zip(*np.unique([r[5] for r in rows], return_counts=True)))}")
    ratio = np.array([r[8] for r in rows])
    smac = np.array([r[7] for r in rows])
    for lo, hi in ((0, 0.3), (0.3, 0.5), (0.5, 0.7), (0.7, 10)):
        sel = (ratio >= lo) & (ratio < hi)
        if sel.any():
            print(f"static: f/f_p1 in [{lo}, {hi}): n={sel.sum()}, MAC min {smac[sel].min():.4f} median {np.median(smac[sel]):.4f}")


if __name__ == "__main__":
    main()
