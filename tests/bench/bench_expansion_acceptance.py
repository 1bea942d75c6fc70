"""Acceptance figures: auto vs forced EMS (the naive method, side by side) on the built-in plate.

Run by hand:  python tests/bench/bench_expansion_acceptance.py [--mesh 57x53] [--no-patch]

Same scenario as tests/expansion/test_acceptance_plate.py: truth = plate with G_xz -15%,
G_yz +10%, densities +5% and (unless --no-patch) a soft patch, core shear -40% over
x 0.25..0.35 m, y 0.15..0.25 m; 13 off-node sensors, 2% noise; layouts default, grid, random
(seed 7) and the study's staggered one.  Prints per mode the full-field mass-weighted MAC
against the truth for auto and forced EMS, the method auto used, whether forced EMS warned,
and the process CPU time per call.
"""

import argparse
import time

import numpy as np
import xarray as xr

from hcdamp.expansion.correlate import mac
from hcdamp.expansion.expand import expand
from hcdamp.expansion.femodes import fe_modes
from hcdamp.expansion.measured import measured_modes
from hcdamp.expansion.sensors import map_sensors
from hcdamp.validation.studies.expansion_stability import TARGETS, perturbed_truth, study_layouts

PATCH = ((0.25, 0.35), (0.15, 0.25), 0.6)


def layouts():
    s = study_layouts(0)
    return {"default": s["default"], "grid": s["grid"],
            "random": np.random.default_rng(7).uniform([-0.6, -0.55], [0.6, 0.55], size=(13, 2)),
            "staggered": s["staggered"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default="57x53")  # no default sensor on a node (56x52: five are)
    ap.add_argument("--no-patch", action="store_true")
    a = ap.parse_args()
    nominal, truth, ft, St = perturbed_truth(a.mesh, patch=None if a.no_patch else PATCH)
    _, _, f_nopatch, S_nopatch = perturbed_truth(a.mesh)
    half_l, half_w = nominal.props.length_m / 2, nominal.props.width_m / 2
    fe = fe_modes(nominal.fe, fmax_hz=2.0 * ft.max())
    print(f"mesh {a.mesh} ({nominal.fe.K.shape[0]} DOFs); truth {np.round(ft, 2).tolist()} Hz "
          f"({truth.meta.get('element_scale', 'no patch')}); without the patch {np.round(f_nopatch, 2).tolist()} Hz, "
          f"MAC patch vs no patch {np.round(np.diag(mac(St, S_nopatch, truth.fe.M)), 5).tolist()}")
    print("| layout | mode | auto MAC | auto method | EMS MAC | EMS warned | gap | noise gain |")
    print("|---|---|---|---|---|---|---|---|")
    times = {"auto": [], "ems": []}
    for k, (name, xy) in enumerate(layouts().items()):
        sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(13)], "x": ("channel", xy[:, 0]),
                                  "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * 13)})
        sm = map_sensors(nominal.fe.dofs, sens, outline=(-half_l, half_l, -half_w, half_w))
        on_node = int(np.sum(np.diff(sm.C.tocsr().indptr) == 1))
        phi = (sm.C @ St.T).T
        phi = phi + 0.02 * np.abs(phi).max(axis=1, keepdims=True) * np.random.default_rng(k).standard_normal(phi.shape)
        md = measured_modes(ft, phi, sm.channels)
        t0 = time.process_time()
        auto = expand(nominal.fe, sm, md, method="auto", fe=fe)
        t1 = time.process_time()
        ems = expand(nominal.fe, sm, md, method="ems")
        t2 = time.process_time()
        times["auto"].append(t1 - t0)
        times["ems"].append(t2 - t1)
        am = np.diag(mac(auto.shape.values, St, truth.fe.M))
        em = np.diag(mac(ems.shape.values, St, truth.fe.M))
        for i, t in enumerate(TARGETS):
            print(f"| {name} ({on_node} on nodes) | {t} | {am[i]:.4f} | {auto.method_used.values[i]} | {em[i]:.4f} | "
                  f"{'yes' if ems.warning.values[i] else 'no'} | {100 * ems.gap.values[i]:+.1f}% | {ems.noise_gain.values[i]:.3g} |")
    print(f"process CPU time per layout (s): auto {np.round(times['auto'], 2).tolist()}, "
          f"forced EMS {np.round(times['ems'], 2).tolist()}")


if __name__ == "__main__":
    main()
