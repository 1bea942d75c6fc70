"""What if the plate's own damping were a loss factor in L1? The calibration's sensitivity (hand-run).

    python tests/bench/bench_calibration_plate_damping.py [--workers 2]

L1 (and L2) damp each bare mode with a viscous modal dashpot, ``2 i zeta_k Omega_k w``: when
the particles only add mass, a mode's damping ratio falls as ``f_loaded / f_bare``.  L0 instead
gives each loaded mode the bare mode's ratio, as a structural loss factor would
(``Omega_k^2 (1 + 2 i zeta_k)``).  The source does not say which holds for its plate.

This what-if replaces, in this process only, L1's modal receptance by the loss-factor form
and reruns ``hcdamp calibrate`` at its defaults on Table 5.  It prints the rigid-bed limit (free
mass fraction 0.02, 75 % fill), which should now match L0's damping, and every candidate's
cross-validation.  It is an investigation, not an option of the product.
"""

import argparse

import numpy as np


def loss_factor_receptance(modes, phi_points, w, base_accel=1.0):
    """:func:`hcdamp.dem.coupling.receptance.plate_receptance` with ``Omega^2 (1 + 2 i zeta) - w^2``."""
    om = 2 * np.pi * modes["frequency"].values
    zeta = modes["damping_ratio"].values
    hinv = 1.0 / (om[None] ** 2 * (1 + 2j * zeta[None]) - w[:, None] ** 2)
    a0 = base_accel * (1.0 + w[:, None] ** 2 * ((hinv * modes["participation"].values[None]) @ phi_points.T))
    gm = w[:, None, None] ** 2 * ((phi_points[None] * hinv[:, None, :]) @ phi_points.T)
    return hinv, gm, a0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    import hcdamp.dem.coupling.harmonic as harmonic
    from hcdamp.dem.coupling.lumped import simulate_l0
    from hcdamp.validation.calibration import calfile, forward, parameters, run

    test = calfile.read_test()
    scene = run.configuration_scene(test, test["configurations"][1])
    rigid = parameters.values(("free_mass_fraction",), (0.02,))
    viscous = forward.evaluate(forward.make_rig(scene), rigid)
    harmonic.plate_receptance = loss_factor_receptance  # the what-if, in this process only
    loss = forward.evaluate(forward.make_rig(scene), rigid)
    modes, _ = simulate_l0(scene)
    l0 = {str(lab): float(z) for lab, z in zip(modes.label.values, modes.damping_ratio.values)}
    print("rigid beds (free mass fraction 0.02), 75 % fill, half-power:")
    for k, lab in enumerate(viscous["labels"]):
        print(f"  {lab}: {viscous['frequency_hz'][k]:.1f} Hz  viscous {viscous['half-power'][k]:.4f}  "
              f"loss factor {loss['half-power'][k]:.4f}  L0 {l0.get(lab, float('nan')):.4f}")
    cal = run.calibrate(test, workers=a.workers)
    print("calibration with a loss-factor plate:")
    for c in cal["candidates"]:
        cv = c["cv"]
        print(f"  {c['name']:<22} LOFO {100 * cv['mean_abs_error']:5.1f}%  worst fold "
              f"{100 * cv['worst_fold_mean_abs_error']:5.1f}%  cover {100 * cv['coverage_90']:3.0f}%  "
              + "; ".join(f"{p['name']} {p['median']:.3g} [{p['interval_90'][0]:.3g}, {p['interval_90'][1]:.3g}]"
                          for p in c["posterior"]))
    n = cal["selection_cv"]
    print(f"  nested: {100 * n['mean_abs_error']:.1f}%, worst fold {100 * n['worst_fold_mean_abs_error']:.1f}%")


if __name__ == "__main__":
    main()
