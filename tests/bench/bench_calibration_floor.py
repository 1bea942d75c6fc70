"""How low can a calibration's error on Table 5 go? Two floors (hand-run).

    python tests/bench/bench_calibration_floor.py [--points 300] [--workers 2]

1. Empirical fits of the 12 experimental values, scored like ``hcdamp calibrate`` (leave one
   fill out, least squares on log damping, mean |relative error| of the held-out medians):
   a damping per mode independent of fill; added damping proportional to fill, one factor per
   mode; added damping proportional to fill and to the bare damping, one factor.  They predict
   nothing outside Table 5; they show how much of the error is the test's own scatter.
2. The in-sample mean |error| (fitted to all 12 values: a lower bound on any cross-validated
   error) of the L1 forward model over a random log-uniform search of the acting mass fraction
   [0.02, 1], the dissipation scale [0.1, 3], the drive factor [0.5, 2] and a factor on the
   maps' frequency axis [0.5, 4] (a stiffer or softer resting bed) together.  Read by the
   calibration's default estimator.
"""

import argparse
import multiprocessing as mp
from dataclasses import replace

import numpy as np
from scipy.optimize import least_squares

FILLS = np.array([0.5, 0.75, 0.861])


def _measured():
    """Table 5's experiment as the calibration reads it, and its bare-plate row (0 % fill)."""
    from hcdamp.data.reference import load_damping_table
    from hcdamp.validation.calibration.calfile import read_test

    test = read_test()
    z = np.array([list(c["measured"].values()) for c in test["configurations"]])
    z0 = load_damping_table()["exp"].sel(fill_fraction=0.0).values
    return test, z, z0


def _lofo(model, n_par, z, z0):
    errs = []
    for k in range(len(FILLS)):
        train = [i for i in range(len(FILLS)) if i != k]

        def res(p):
            return (np.log(model(p, FILLS[train], z0)) - np.log(z[train])).ravel()

        best = min((least_squares(res, x0) for x0 in np.random.default_rng(0).uniform(-3, 1, (20, n_par))),
                   key=lambda r: r.cost)
        errs.append(np.abs(model(best.x, FILLS[[k]], z0)[0] / z[k] - 1))
    return float(np.mean(errs))


def empirical(z, z0):
    fits = {
        "damping per mode, independent of fill (4 numbers)":
            (lambda p, f, z0: np.broadcast_to(np.exp(p)[None, :], (len(f), 4)), 4),
        "added damping = c_mode x fill (4 numbers)":
            (lambda p, f, z0: z0 + np.exp(p)[None, :] * f[:, None], 4),
        "added damping = c x bare damping x fill (1 number)":
            (lambda p, f, z0: z0 * (1 + np.exp(p[0]) * f[:, None]), 1),
    }
    for name, (model, n) in fits.items():
        print(f"  {name:<55} LOFO mean |error| {100 * _lofo(model, n, z, z0):5.1f}%")


_STATE = {}


def _evaluate(point):
    from hcdamp.validation.calibration import forward

    a, s, d, fs = point
    out = []
    for rig in _STATE["rigs"]:
        maps = [m.assign_coords(frequency=m.frequency * fs) for m in rig.maps]
        r = forward.evaluate(replace(rig, maps=maps), {"free_mass_fraction": 1.0, "acting_mass_fraction": a,
                                                       "dissipation_scale": s, "drive_factor": d})
        out.append(r[forward.ESTIMATORS[0]])
    return np.array(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=300)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    from hcdamp.validation.calibration import forward, run

    test, z, z0 = _measured()
    print("1. empirical fits of Table 5's experiment:")
    empirical(z, z0)
    _STATE["rigs"] = [forward.make_rig(run.configuration_scene(test, c)) for c in test["configurations"]]
    lo, hi = np.log([0.02, 0.1, 0.5, 0.5]), np.log([1.0, 3.0, 2.0, 4.0])
    points = np.exp(lo + (hi - lo) * np.random.default_rng(1).random((a.points, 4)))
    with mp.get_context("fork").Pool(a.workers) as pool:
        zs = pool.map(_evaluate, [tuple(p) for p in points], chunksize=4)
    scored = []
    for p, zm in zip(points, zs):
        e = np.abs(zm / z - 1)
        if np.isfinite(e).all():
            scored.append((float(e.mean()), p))
    scored.sort(key=lambda t: t[0])
    print(f"2. L1, in-sample over {a.points} random points ({len(scored)} with every value identified); best five:")
    for e, p in scored[:5]:
        print(f"  {100 * e:5.1f}%  acting mass {p[0]:.3f}, dissipation {p[1]:.3f}, drive {p[2]:.3f}, "
              f"map frequency factor {p[3]:.3f}")


if __name__ == "__main__":
    main()
