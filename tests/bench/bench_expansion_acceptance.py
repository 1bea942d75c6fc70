"""Acceptance figures: auto vs forced EMS (the naive method, side by side) on the built-in plate.

Run by hand:  /work/venv/bin/python tests/bench/bench_expansion_acceptance.py [--mesh 56x52]

Same scenario as tests/expansion/test_acceptance_plate.py: truth = plate with G_xz -15%,
G_yz +10%, densities +5%; 13 off-node sensors, 2% noise; layouts default, grid, random
(seed 7).  Prints per mode the full-field mass-weighted MAC against the truth for auto and
forced EMS, the method auto used, and whether forced EMS warned; plus wall times.
"""

import argparse
import time

import numpy as np
import xarray as xr

from data import load_plate, load_sensors
from dem.plate import build_plate, solve_modes
from expansion.correlate import mac
from expansion.expand import expand
from expansion.femodes import fe_modes
from expansion.measured import measured_modes
from expansion.sensors import map_sensors

TARGETS = ("(1,1)", "(3,1)", "(1,3)", "(3,3)")


def layouts():
    d = load_sensors()
    gx, gy = np.meshgrid([-0.5, -0.17, 0.17, 0.5], [-0.4, 0.0, 0.4])
    return {
        "default": np.column_stack([d.x.values, d.y.values]),
        "grid": np.vstack([np.column_stack([gx.ravel(), gy.ravel()]), [[0.02, 0.03]]]),
        "random": np.random.default_rng(7).uniform([-0.6, -0.55], [0.6, 0.55], size=(13, 2)),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default="56x52")
    a = ap.parse_args()
    p0 = load_plate()
    nominal = build_plate(mesh=a.mesh)
    truth = build_plate(props=load_plate(gxz_pa=0.85 * p0.gxz_pa, gyz_pa=1.10 * p0.gyz_pa,
                                         face_density_kg_m3=1.05 * p0.face_density_kg_m3,
                                         core_density_kg_m3=1.05 * p0.core_density_kg_m3), mesh=a.mesh)
    tm = solve_modes(truth, 12)
    idx = [list(tm.label.values).index(t) for t in TARGETS]
    ft, St = tm.frequency.values[idx], tm.shape.values[idx]
    outline = (-p0.length_m / 2, p0.length_m / 2, -p0.width_m / 2, p0.width_m / 2)
    fe = fe_modes(nominal.fe, fmax_hz=2.0 * ft.max())
    print(f"mesh {a.mesh} ({nominal.fe.K.shape[0]} DOFs); truth {np.round(ft, 1).tolist()} Hz")
    print("| layout | mode | auto MAC | auto method | EMS MAC | EMS warned | gap | noise gain |")
    print("|---|---|---|---|---|---|---|---|")
    times = {"auto": [], "ems": []}
    for k, (name, xy) in enumerate(layouts().items()):
        sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(13)], "x": ("channel", xy[:, 0]),
                                  "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * 13)})
        sm = map_sensors(nominal.fe.dofs, sens, outline=outline)
        phi = (sm.C @ St.T).T
        phi = phi + 0.02 * np.abs(phi).max(axis=1, keepdims=True) * np.random.default_rng(k).standard_normal(phi.shape)
        md = measured_modes(ft, phi, sm.channels)
        t0 = time.perf_counter()
        auto = expand(nominal.fe, sm, md, method="auto", fe=fe)
        t1 = time.perf_counter()
        ems = expand(nominal.fe, sm, md, method="ems")
        t2 = time.perf_counter()
        times["auto"].append(t1 - t0)
        times["ems"].append(t2 - t1)
        am = np.diag(mac(auto.shape.values, St, truth.fe.M))
        em = np.diag(mac(ems.shape.values, St, truth.fe.M))
        for i, t in enumerate(TARGETS):
            print(f"| {name} | {t} | {am[i]:.4f} | {auto.method_used.values[i]} | {em[i]:.4f} | "
                  f"{'yes' if ems.warning.values[i] else 'no'} | {100 * ems.gap.values[i]:+.1f}% | {ems.noise_gain.values[i]:.3g} |")
    print(f"wall time per layout (s): auto {np.round(times['auto'], 2).tolist()}, forced EMS {np.round(times['ems'], 2).tolist()}")


if __name__ == "__main__":
    main()
