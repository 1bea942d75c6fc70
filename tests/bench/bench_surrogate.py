"""Benchmarks of the L1 surrogate (run by hand; results in BENCHMARKS.md (surrogate)).

1. Harmonic balance: our vectorised Newton (exact Jacobian, all lines at once) against the
   naive solver, scipy.optimize.root (MINPACK hybr) line by line with continuation from the
   previous line, on the paper's scene at 75% fill with the shipped map.  Same equations,
   same tolerance; agreement and CPU ratio (median of 3).
2. L1 against L2 on the paper's test (99 s sweep, N_rep = 100 x 27 spheres): L2 CPU time is
   measured on a short run of the coupled transient and scaled by its particle-steps.
3. Table 5 by L1 with cached maps: wall time with and without the EMA of the FRFs.

    python tests/bench/bench_surrogate.py
"""

import json
import os
import statistics
import tempfile
import time
import warnings
from dataclasses import replace

import numpy as np
from scipy import optimize

from hcdamp.dem.coupling import harmonic
from hcdamp.dem.coupling.modal import modal_plate, point_rows, sensor_rows
from hcdamp.dem.coupling.scene import G, load_scene
from hcdamp.dem.coupling.surrogate import DescribingFunction, load_map
from hcdamp.dem.coupling.transient import resolve_n_rep


def setup(fill=0.75):
    scene = load_scene().with_fill(fill)
    plate, modes = modal_plate(scene)
    pts = harmonic.patch_points(scene.patches)
    phi_p = point_rows(plate, modes, pts.x.values, pts.y.values)[:, 0, :]
    phi_s = sensor_rows(plate, modes, scene.sensor_table())
    return scene, modes, pts, phi_p, phi_s, [load_map(fill)]


def naive(modes, phi_p, pts, maps, f, accel_g=0.5, tol=1e-6):
    """scipy.optimize.root (hybr) per line, continuation from the previous line."""
    fn = DescribingFunction(maps[0])
    mass = pts.particle_mass_kg.values
    Om = 2 * np.pi * modes.frequency.values
    z = modes.damping_ratio.values
    gam = modes.participation.values
    Ab = accel_g * G
    u = None
    out = np.empty((f.size, mass.size))
    fails = 0
    for k, fk in enumerate(f):
        w = 2 * np.pi * fk
        Hinv = 1 / (Om**2 - w**2 + 2j * z * Om * w)
        a0 = Ab * (1 + w**2 * phi_p @ (Hinv * gam))
        Gm = w**2 * (phi_p * Hinv) @ phi_p.T

        def resid(v):
            D = fn.dynamic_mass_ratio(np.exp(v), fk)[0] * mass
            a = np.linalg.solve(np.eye(mass.size) - Gm * D[None, :], a0)
            return np.log(np.abs(a) / G) - v

        if u is None:
            D0 = mass
            u = np.log(np.abs(np.linalg.solve(np.eye(mass.size) - Gm * D0[None, :], a0)) / G)
        sol = optimize.root(resid, u, method="hybr", tol=tol * 1e-2)
        fails += not (sol.success and np.abs(resid(sol.x)).max() < tol)
        u = sol.x
        out[k] = np.exp(u)
    return out, fails


def median_time(fn, n=3):
    times, res = [], None
    for _ in range(n):
        t = time.process_time()
        res = fn()
        times.append(time.process_time() - t)
    return statistics.median(times), res


def bench_solver():
    _, modes, pts, phi_p, phi_s, maps = setup()
    f = np.arange(10.0, 1000.01, 0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_ours, sol = median_time(lambda: harmonic.harmonic_balance(modes, phi_p, phi_s, pts, maps, f))
        t_naive, (u_naive, fails) = median_time(lambda: naive(modes, phi_p, pts, maps, f))
    u = sol.cell_accel.values
    agree = np.abs(np.log(u / u_naive)).max(axis=1)
    return {
        "lines": int(f.size), "points": int(pts.sizes["point"]), "modes": int(modes.sizes["mode"]),
        "ours_cpu_s": t_ours, "naive_cpu_s": t_naive, "speedup": t_naive / t_ours,
        "ours_unconverged": int((~sol.converged.values).sum()), "naive_unconverged": int(fails),
        "lines_agreeing_1e-4": int((agree < 1e-4).sum()), "lines_multivalued": int((sol.branches.values > 1).sum()),
        "max_log_amplitude_difference": float(agree.max()),
    }


def bench_l1_vs_l2(sim_s=0.004):
    from hcdamp.dem.coupling.transient import simulate_l2

    scene = load_scene()  # paper: 75%, N_rep 100, 99 s sweep 10-1000 Hz
    full_s = scene.excitation.duration_s + scene.settle_s
    short = replace(scene, excitation=replace(scene.excitation, duration_s=sim_s), settle_s=0.001)
    t = time.process_time()
    rec = simulate_l2(short, progress=False)
    l2_short = time.process_time() - t
    rate = float(rec.attrs.get("particle_steps_per_s", np.nan))
    steps = full_s / scene.dt
    n_particles = sum(n * p.particles_per_cell for n, p in zip(resolve_n_rep(scene), scene.patches))
    l2_full = steps * n_particles / rate
    t = time.process_time()
    harmonic.solve_scene(scene)
    l1 = time.process_time() - t
    return {"l2_short_run_cpu_s": l2_short, "l2_short_sim_s": sim_s, "l2_particle_steps_per_s": rate,
            "l2_full_sweep_cpu_s_estimate": l2_full, "l1_cpu_s": l1, "l1_over_l2_cost_ratio": l2_full / l1}


def bench_table5():
    from hcdamp.validation import sweep
    from hcdamp.validation.sweep import table5_study

    out = {}
    for ema in ("half-power", None):
        sweep.MODAL_CACHE is not None and sweep.MODAL_CACHE.clear()
        t = time.perf_counter()
        ds = table5_study([0.5, 0.639, 0.75, 0.861, 0.944, 1.0], ema_method=ema)
        out[f"wall_s_ema_{ema}"] = time.perf_counter() - t
        out[f"summary_{ema}"] = json.loads(ds.attrs["summary_json"])
    return out


if __name__ == "__main__":
    os.environ.setdefault("HCDAMP_CACHE", tempfile.mkdtemp())  # the shipped maps, not a user cache
    print("nproc", os.cpu_count(), "load", os.getloadavg())
    res = {"solver": bench_solver()}
    print(json.dumps(res["solver"], indent=1))
    res["table5"] = bench_table5()
    print(json.dumps({k: v for k, v in res["table5"].items() if k.startswith("wall")}, indent=1))
    res["l1_vs_l2"] = bench_l1_vs_l2()
    print(json.dumps(res["l1_vs_l2"], indent=1))
    with open(os.path.join(tempfile.gettempdir(), "bench_surrogate.json"), "w") as fh:
        json.dump(res, fh, indent=1)
