"""Per-cell describing function inside L2 vs the L1 map vs the bare cell engine (issue 7, (3,1) at 75%).

Decisive experiment for the residual L1/L2 gap on mode (3,1): the coupled transient
(:func:`hcdamp.dem.coupling.transient.simulate_l2`'s loop, replicated here with probes, one
output sample per kernel call) records for every representative cell, over the second
half of each stepped-sine dwell,

* its wall motion: first-harmonic absolute acceleration amplitude ``Gamma`` (g) from the
  plate's modal velocities and the base velocity at the output samples, and the wall
  acceleration's higher harmonics and peak;
* its first-harmonic wall force, from the particles' vertical momentum
  (``F_on_walls = -(dP_z/dt + M g)``: P_z is step-like, so 12.8 kHz sampling resolves its
  first harmonic, where point samples of the spiky contact force would alias), as
  ``mu - i kappa = -F / (m a)`` (the map's definition), and ``kappa`` also from the walls'
  work (power) as a check;

then compares that in-situ describing function with the shipped map at the same (Gamma, f)
and with the bare cell engine there (same N, material, contact, dt; 16 fresh packings,
settled from rest, the map's 4 discarded + 16 measured cycles): under the pure sine, under
the sine plus the L2 cell's measured 2nd and 3rd harmonics, and replaying the L2 cell's
whole recorded wall motion.  ``layout`` is the like-for-like test: L1's harmonic balance on
L2's own cell positions with the maps and with the in-situ D.  Run by hand:

    python tests/bench/bench_surrogate_cells.py l2 N_REP DWELL_S F1,F2,... OUT.json  (+ OUT.npz)
    python tests/bench/bench_surrogate_cells.py prescribed OUT.json CELLS [F1,F2,... [RUN_IN_CYCLES]]
    python tests/bench/bench_surrogate_cells.py replay OUT.npz CELL F T_START T_END CELLS [T_MEASURE]
    python tests/bench/bench_surrogate_cells.py layout OUT.json shipped|MAP.h5 ...
    python tests/bench/bench_surrogate_cells.py finemap MAP.h5 CELLS [fine|dense]
    python tests/bench/bench_surrogate_cells.py lines F1,F2,... shipped|MAP.h5 ...
    python tests/bench/bench_surrogate_cells.py history F G1,G2,... [CELLS BLOCKS RUN_IN_CYCLES]
    python tests/bench/bench_surrogate_cells.py summary OUT.json T_FROM T_TO
    python tests/bench/bench_surrogate_cells.py probe
    python tests/bench/bench_surrogate_cells.py second F G [CELLS RUN_IN_CYCLES]

``second`` is the session-5 scan behind the two-harmonic maps: (mu, kappa) of run-in beds under
a wall acceleration ``G (cos wt + r cos(2wt + phi))``, r = 0, 0.5, 1 and phi = 0, 90, 180, 270 deg.
"""

import json
import math
import sys
import time
import warnings

import numpy as np

from hcdamp.dem.coupling import second_harmonic, surrogate
from hcdamp.dem.coupling._coupled_kernel import coupled_chunk
from hcdamp.dem.coupling.modal import modal_plate, point_rows, propagator, sensor_rows
from hcdamp.dem.coupling.scene import G
from hcdamp.dem.coupling.transient import _ensemble, cell_layout, predeflect
from hcdamp.dem.coupling.excitation import base_acceleration
from hcdamp.dem.particles import kernels as K

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from bench_l1_l2 import _scene, first_harmonic  # noqa: E402


def l2_cells(n_rep, dwell, freqs, series_path=None):
    """Instrumented coupled transient; per-dwell, per-cell wall motion and force harmonics."""
    scene = _scene(n_rep, {"kind": "stepped-sine", "amplitude_g": 0.5, "frequencies_hz": freqs, "dwell_s": dwell})
    plate, modes = modal_plate(scene)
    layout = cell_layout(scene)
    nm = modes.sizes["mode"]
    sps, dt = scene.steps_per_sample, scene.dt
    n_settle = sps * int(math.ceil(scene.settle_s / (sps * dt)))
    n_total = n_settle + sps * int(math.ceil(scene.excitation.duration_s * scene.fs))
    block = max(b for b in range(1, 9) if sps % b == 0)
    A, B = propagator(modes.omega.values, modes.damping_ratio.values, dt)
    gamma = np.ascontiguousarray(modes.participation.values)
    rows = np.ascontiguousarray(point_rows(plate, modes, layout["x"], layout["y"]))
    scale = layout["scale"]
    s1z = sensor_rows(plate, modes, scene.sensor_table().sel(channel=["1Z"]))[0]
    ens = _ensemble(scene, layout)
    q, g_dem = predeflect(ens, rows, scale, modes.omega.values)
    qd, base = np.zeros(nm), np.zeros(2)
    ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction = ens.arrays()
    npart = ip[:, K.NP]
    m_cell = float(npart[0] * ens.contact.mass)
    out_qd, out_vb = np.zeros((1, nm)), np.zeros(1)
    n_samples = (n_total - n_settle) // sps
    vel = np.zeros((n_samples, len(scale)))  # wall velocity (absolute), m/s
    pz = np.zeros((n_samples, len(scale)))  # particles' vertical momentum, kg m/s
    work = np.zeros((n_samples, len(scale)))  # walls' work on the particles, J
    v1z, vb = np.zeros(n_samples), np.zeros(n_samples)  # sensor 1Z and base velocity, m/s
    t0 = time.process_time()
    for s in range(n_total // sps):
        step0 = s * sps
        t_mid = (np.arange(step0, step0 + sps) + 0.5 - n_settle) * dt
        a_mid = base_acceleration(scene.excitation, t_mid, None, scene.fs)
        coupled_chunk(sps, step0, sps, block, A, B, gamma, rows, scale, a_mid, q, qd, base, g_dem,
                      ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction, out_qd, out_vb)
        k = s + 1 - n_settle // sps  # sample index of the state after this call (time k / fs)
        if 0 <= k < n_samples:
            vel[k] = rows[:, 0, :] @ qd + base[1]
            pz[k] = ens.contact.mass * ps[:, K.VZ, :].sum(axis=1)
            work[k] = en[:, K.E_WALL]
            v1z[k], vb[k] = s1z @ qd + base[1], base[1]
    cpu = time.process_time() - t0
    t = np.arange(n_samples) / scene.fs
    if series_path is not None:  # the wall velocities, for replaying them on the bare engine
        np.savez(series_path, t=t, vel=vel, pz=pz, v1z=v1z, vb=vb, x=layout["x"], y=layout["y"], dt=dt)
    n = int(round(dwell * scene.fs))
    lines = []
    for i, f in enumerate(freqs):
        w = 2 * np.pi * f
        sl = slice(i * n + n // 2, (i + 1) * n)
        cells = []
        for c in range(len(scale)):
            v1 = first_harmonic(vel[sl, c], t[sl], f)
            p1 = first_harmonic(pz[sl, c], t[sl], f)
            a1 = 1j * w * v1  # complex amplitudes, e^{+i w t} convention of first_harmonic's conj
            f1 = -1j * w * p1
            dm = -f1 / (m_cell * a1)
            acc = np.gradient(vel[sl, c], t[sl])
            harm = [1j * k * w * first_harmonic(vel[sl, c], t[sl], k * f) / a1 for k in (2, 3)]
            T = t[sl][-1] - t[sl][0]
            power = (work[sl, c][-1] - work[sl, c][0]) / T  # walls' work on the particles: what they lose
            cells.append(dict(cell=c, x=float(layout["x"][c]), y=float(layout["y"][c]), accel_g=abs(a1) / G,
                              mass_ratio=float(dm.real), damping_ratio=float(-dm.imag),
                              damping_ratio_power=float(2 * power / (m_cell * w * abs(v1) ** 2)),
                              harmonic_2_over_1=abs(harm[0]), harmonic_3_over_1=abs(harm[1]),
                              harmonics_over_1=[[float(h.real), float(h.imag)] for h in harm],
                              a1=[float(a1.real), float(a1.imag)],
                              peak_over_first=float(np.abs(acc).max() / abs(a1))))
        T = first_harmonic(v1z[sl], t[sl], f) / first_harmonic(vb[sl], t[sl], f)
        lines.append(dict(frequency_hz=f, cells=cells, T_1Z=[float(T.real), float(T.imag)]))
    return dict(l2_T_1Z=[line["T_1Z"] for line in lines], n_rep=n_rep, dwell_s=dwell, frequencies_hz=freqs, dt=dt, particles_per_cell=int(npart[0]),
                particle_mass_per_cell_kg=m_cell, cpu_s=cpu, lines=lines)


_SETTLED = {}


def _settled(n, cells, dt, seed, run_in_cycles=0):
    """Settled map-protocol cells, cached per (n, cells, dt, seed, run-in): a fresh copy.

    ``run_in_cycles = 0`` is the poured bed of the maps before session 4 (the forms of the
    sessions 2-3 sections); the shipped maps now use ``surrogate.DEFAULT_GRID.run_in_cycles``.
    """
    key = (n, cells, dt, seed, run_in_cycles)
    if key not in _SETTLED:
        grid = surrogate.MapGrid(cells=cells, dt_s=dt, seed=seed, run_in_cycles=run_in_cycles)
        _SETTLED[key] = surrogate._settled_cells(n, "acrylic", "coulomb", grid, impact_speed=1.0)
    return _SETTLED[key].copy()


def prescribed_point(n, accel_g, ratios, f, dt, cells, discard, measured, seed=0, run_in_cycles=0):
    """(mu, kappa) per cell under a first harmonic of `accel_g` plus harmonics ``k = 2, 3..``.

    ``ratios[k-2]`` is the complex ratio of the k-th harmonic of the wall acceleration to the
    first (the L2 cell's); the force's first harmonic is projected on the first harmonic's phase.
    """
    ens = _settled(n, cells, dt, seed, run_in_cycles)
    m = n * surrogate.particle_mass_kg("acrylic")
    w = 2 * np.pi * f
    a_hat = [accel_g * G] + [accel_g * G * complex(*r) for r in ratios]
    spc = 1 / (f * dt)

    def series(s0, ns):
        t1 = (s0 + np.arange(1, ns + 1)) * dt
        return t1, second_harmonic.wall_motion(a_hat, w, t1, dt)

    s0 = 0
    for ns in (int(round(discard * spc)), int(round(measured * spc))):
        t1, kin = series(s0, ns)
        out = ens.run_prescribed(kin)
        s0 += ns
    T = ns * dt
    fz = out[:, :, 0] - out[:, :, 0].mean(axis=0)
    F1 = 2 / T * (fz * np.exp(-1j * w * t1)[:, None]).sum(axis=0) * dt
    dm = -F1 / (m * a_hat[0])
    return dict(mass=dm.real.tolist(), damping=(-dm.imag).tolist())


def second_scan(f, accel_g, cells=8, run_in_cycles=160):
    """Print (mu, kappa) +- s.e. over `cells` run-in packings under a second harmonic r e^{i phi} (75% fill)."""
    for r, p in [(0.0, 0)] + [(r, p) for r in (0.5, 1.0) for p in (0, 90, 180, 270)]:
        z = r * np.exp(1j * np.radians(p))
        res = prescribed_point(27, accel_g, [(z.real, z.imag)] if r else [], f, 1e-6, cells, 4, 16,
                               run_in_cycles=run_in_cycles)
        k = np.array(res["damping"])
        print(f"f {f:g} Hz, {accel_g:g} g, r {r:g}, phi {p:3d} deg: mu {np.mean(res['mass']):.3f} "
              f"kappa {k.mean():.3f} +- {k.std(ddof=1) / np.sqrt(k.size):.3f}", flush=True)


def prescribed(path, cells=16, lines=None, run_in_cycles=0):
    """Add the engine under the L2 cells' own multi-harmonic wall motion (group means) to an `l2` JSON
    (beds poured, or run in by `run_in_cycles`)."""
    with open(path) as fh:
        res = json.load(fh)
    n = res["particles_per_cell"]
    grid = surrogate.DEFAULT_GRID
    t0 = time.process_time()
    for line in res["lines"]:
        f = line["frequency_hz"]
        if lines is not None and f not in lines:
            continue
        groups = {}
        for c in line["cells"]:
            groups.setdefault(round(abs(c["x"]), 4), []).append(c)
        line["prescribed"] = []
        for key, cs in sorted(groups.items()):
            a = float(np.mean([c["accel_g"] for c in cs]))
            # in the frame where the first harmonic has phase 0: r_k -> r_k exp(-i (k-1) arg a1)
            ratios = np.mean([[complex(*h) * np.exp(-1j * k * np.angle(complex(*c["a1"])))
                               for k, h in enumerate(c["harmonics_over_1"], start=1)] for c in cs], axis=0)
            ratios = [[float(r.real), float(r.imag)] for r in ratios]
            e = prescribed_point(n, a, ratios, f, grid.dt_s, cells, grid.discard_cycles, grid.cycles,
                                 run_in_cycles=run_in_cycles)
            e1 = prescribed_point(n, a, [], f, grid.dt_s, cells, grid.discard_cycles, grid.cycles,
                                  run_in_cycles=run_in_cycles)
            g = dict(x=key, accel_g=a, ratios=ratios,
                     l2_mass=float(np.mean([c["mass_ratio"] for c in cs])),
                     l2_damping=float(np.mean([c["damping_ratio"] for c in cs])),
                     multi_mass=float(np.mean(e["mass"])), multi_damping=float(np.mean(e["damping"])),
                     multi_damping_se=float(np.std(e["damping"], ddof=1) / np.sqrt(cells)),
                     sine_mass=float(np.mean(e1["mass"])), sine_damping=float(np.mean(e1["damping"])),
                     sine_damping_se=float(np.std(e1["damping"], ddof=1) / np.sqrt(cells)))
            line["prescribed"].append(g)
            print(f"{f:6.1f} x={key:.3f} G={a:.2f} |a2/a1|={abs(complex(*ratios[0])):.2f} |a3/a1|={abs(complex(*ratios[1])):.2f}"
                  f"  L2 mu {g['l2_mass']:.3f} k {g['l2_damping']:.3f} | sine+harmonics mu {g['multi_mass']:.3f}"
                  f" k {g['multi_damping']:.3f}+-{g['multi_damping_se']:.3f} | sine mu {g['sine_mass']:.3f}"
                  f" k {g['sine_damping']:.3f}+-{g['sine_damping_se']:.3f}", flush=True)
    res["prescribed_engine"] = dict(cells=cells, discard=grid.discard_cycles, measured=grid.cycles,
                                    run_in_cycles=run_in_cycles, cpu_s=time.process_time() - t0)
    with open(path, "w") as fh:
        json.dump(res, fh, indent=1)


def insitu_map(template, accel_g, mass_ratio, damping_ratio, f):
    """A one-frequency map holding an in-situ describing function (values vs accel at `f`)."""
    order = np.argsort(accel_g)
    a = np.asarray(accel_g)[order]
    mu = np.repeat(np.asarray(mass_ratio)[order][:, None], 2, axis=1)
    ka = np.repeat(np.asarray(damping_ratio)[order][:, None], 2, axis=1)
    ds = template.isel(accel=slice(0, a.size), frequency=slice(0, 2)).copy(deep=True)
    ds = ds.assign_coords(accel=a, frequency=[f * 0.999, f * 1.001])
    ds["mass_ratio"].values[:] = mu
    ds["damping_ratio"].values[:] = ka
    ds["mass_ratio_ci"].values[:] = mu[..., None]
    ds["damping_ratio_ci"].values[:] = ka[..., None]
    return ds


FINE_ACCEL_G = (0.7, 1.0, 1.15, 1.3, 1.5, 1.7, 1.95, 2.2, 2.6, 3.0, 4.0)
FINE_FREQUENCY_HZ = (1e6 / 2200, 500.0, 1e6 / 1800, 625.0)  # whole 1 us steps per cycle


#: The default grid's Gamma plus 1.15, 1.5, 1.95, 2.6 g over the steep flank, at 250, 500, 1000 Hz.
DENSE_ACCEL_G = (0.3, 0.7, 1.0, 1.15, 1.3, 1.5, 1.7, 1.95, 2.2, 2.6, 3.0, 4.0, 5.5, 7.5, 11.0, 16.0, 30.0)
DENSE_FREQUENCY_HZ = (250.0, 500.0, 1000.0)


def fine_map(out, cells, kind="fine", seed=0):
    """A local 75% map, `cells` packings: ``fine`` (FINE_*, around the (3,1) resonance) or ``dense`` (DENSE_*)."""
    acc, freq = (FINE_ACCEL_G, FINE_FREQUENCY_HZ) if kind == "fine" else (DENSE_ACCEL_G, DENSE_FREQUENCY_HZ)
    grid = surrogate.MapGrid(accel_g=acc, frequency_hz=freq, cells=cells, seed=seed)
    t0 = time.process_time()
    ds = surrogate.build_map(0.75, grid=grid, workers=1)
    surrogate.write_map(ds, out)
    print(f"{out}: {time.process_time() - t0:.1f} CPU-s")
    print(ds.mass_ratio.to_pandas().round(3))
    print(ds.damping_ratio.to_pandas().round(3))


def l1_lines(freqs, map_paths):
    """L1's (3,1) on the stepped-sine lines with each map: abs(T) at 1Z and the same SDOF fit."""
    from bench_l1_l2 import sdof_fit
    from hcdamp.dem.coupling import harmonic

    scene = _scene(8, {"kind": "stepped-sine", "amplitude_g": 0.5, "frequencies_hz": freqs, "dwell_s": 0.1})
    pm = modal_plate(scene)
    out = {}
    for p in map_paths:
        ds = surrogate.load_map(0.75) if p == "shipped" else surrogate.read_map(p)
        sol, eq = harmonic.solve_scene(scene, maps=[ds], plate_and_modes=pm)
        T = sol.frf.sel(response="1Z").values[:, 0]
        fit = sdof_fit(np.asarray(freqs), T, 515.0)
        out[p] = dict(abs_T=np.abs(T).round(3).tolist(), phase_deg=np.angle(T, deg=True).round(1).tolist(),
                      cell_g=[[float(u.min()), float(u.max())] for u in sol.cell_accel.values],
                      fit_fn_hz=fit[0], fit_zeta=fit[1], fit_zeta_sigma=fit[2])
        print(p, json.dumps(out[p]))
    return out


def replay(npz_path, cell, f, t_start, t_end, cells=16, measure_from=None):
    """The bare engine driven by an L2 cell's recorded wall motion (12.8 kHz velocity, spline).

    `cells` fresh packings (map protocol: settled from rest) follow the motion from `t_start`
    to `t_end` (s after the excitation start); (mu, kappa) from the first harmonic at `f` of
    their wall force over [`measure_from`, `t_end`] (default: the second half of the window).
    """
    from scipy.interpolate import CubicSpline

    d = np.load(npz_path)
    t, v = d["t"], d["vel"][:, cell]
    dt = surrogate.DEFAULT_GRID.dt_s
    spl = CubicSpline(t, v)
    disp = spl.antiderivative()
    ns = int(round((t_end - t_start) / dt))
    t1 = t_start + dt * np.arange(1, ns + 1)
    kin = np.zeros((ns, 6))
    kin[:, 0] = disp(t1) - disp(t_start)
    kin[:, 3] = spl(t1 - 0.5 * dt)
    ens = _settled(int(round(27)), cells, dt, 0)
    m = 27 * surrogate.particle_mass_kg("acrylic")
    out = ens.run_prescribed(kin)
    t_m = 0.5 * (t_start + t_end) if measure_from is None else measure_from
    sel = t1 >= t_m
    w = 2 * np.pi * f
    T = t1[sel][-1] - t1[sel][0] + dt
    fz = out[sel, :, 0] - out[sel, :, 0].mean(axis=0)
    F1 = 2 / T * (fz * np.exp(-1j * w * t1[sel])[:, None]).sum(axis=0) * dt
    ts = (t >= t_m) & (t <= t_end)
    a1 = 1j * w * first_harmonic(v[ts], t[ts], f)
    dm = -F1 / (m * a1)
    res = dict(cell=cell, f=f, window=[t_start, t_end], accel_g=abs(a1) / G, mass=float(dm.real.mean()),
               damping=float(-dm.imag.mean()), damping_se=float(dm.imag.std(ddof=1) / np.sqrt(cells)))
    print(json.dumps(res), flush=True)
    return res


def _first_harmonic_dm(proj, s0, ns, dt, w, accel, m):
    """``(mu, kappa)`` per cell from run_harmonic's projections over steps s0+1 .. s0+ns (the map's formula)."""
    T = ns * dt
    t = (s0 + np.arange(1, ns + 1)) * dt
    mean = proj[:, 2] / T
    fs = 2 / T * (proj[:, 0] - mean * dt * np.sin(w * t).sum())
    fc = 2 / T * (proj[:, 1] - mean * dt * np.cos(w * t).sum())
    return fs / accel / m, -fc / (w * accel / w ** 2) / (m * w)


def history(f, accels, cells=8, blocks=12, run_in_cycles=0, block_cycles=16):
    """Pure sine continued: (mu, kappa) per block of `block_cycles` cycles, settled-from-rest start
    (poured, or run in by ``run_in_cycles`` of the default run-in and settled again)."""
    m = 27 * surrogate.particle_mass_kg("acrylic")
    dt = surrogate.DEFAULT_GRID.dt_s
    w = 2 * np.pi * f
    for a in accels:
        ens = _settled(27, cells, dt, 0, run_in_cycles)
        ns = int(round(block_cycles / (f * dt)))
        print(f"f = {f} Hz, {a} g, {cells} packings, run-in {run_in_cycles} cycles: "
              "mu, kappa (mean, s.e.), kappa of packings 0-3")
        for b in range(blocks):
            s0 = ens.step_count
            mu, ka = _first_harmonic_dm(ens.run_harmonic(a * G / w ** 2, w, ns), s0, ns, dt, w, a * G, m)
            print(f"  cycles {b * block_cycles:4d}-{(b + 1) * block_cycles:4d}: mu {mu.mean():.3f} kappa {ka.mean():.3f}"
                  f" +- {ka.std(ddof=1) / np.sqrt(cells):.3f}  packings 0-3 {ka[:4].mean():.3f}", flush=True)


def probe(f=515.0, a=2.09, cells=8, chunk=78):
    """Check of the momentum probe: first-harmonic D from P_z sampled every `chunk` steps vs the kernel's projection."""
    m = 27 * surrogate.particle_mass_kg("acrylic")
    dt = surrogate.DEFAULT_GRID.dt_s
    w = 2 * np.pi * f
    amp = a * G / w ** 2
    ens = _settled(27, cells, dt, 0)
    ens.run_harmonic(amp, w, int(round(4 / (f * dt))))
    ns = int(round(16 / (f * dt)))
    s0, proj, P, T, done = ens.step_count, np.zeros((cells, 3)), [], [], 0
    while done < ns:
        k = min(chunk, ns - done)
        ens.run_harmonic(amp, w, k, proj)
        done += k
        P.append(ens.contact.mass * ens.ps[:, K.VZ, :].sum(axis=1))
        T.append(ens.step_count * dt)
    mu, ka = _first_harmonic_dm(proj, s0, ns, dt, w, a * G, m)
    P, T = np.array(P), np.array(T)
    P1 = np.array([first_harmonic(P[:, c], T, f) for c in range(cells)])
    dm = -(-1j * w * P1) / (m * (-w ** 2 * amp * -1j))  # w = amp sin(wt): a = Re(i w^2 amp e^{iwt})
    print("projection mu", mu.round(3), "kappa", ka.round(3))
    print("momentum   mu", dm.real.round(3), "kappa", (-dm.imag).round(3))
    print("max |diff| mu %.3f kappa %.3f" % (np.abs(dm.real - mu).max(), np.abs(-dm.imag - ka).max()))


def layout(path, map_paths):
    """Like for like: L1's harmonic balance on L2's own representative positions, maps vs in-situ D.

    The points are the L2 run's cells (same positions, cells and particle mass each); the D's are
    each map in `map_paths` ("shipped" = the shipped 75% map) and, per line, the L2 cell groups'
    measured (Gamma, mu, kappa) as a one-frequency map (:func:`insitu_map`).
    """
    import xarray as xr
    from bench_l1_l2 import sdof_fit
    from hcdamp.dem.coupling import harmonic

    with open(path) as fh:
        res = json.load(fh)
    freqs = np.asarray(res["frequencies_hz"])
    scene = _scene(res["n_rep"], {"kind": "stepped-sine", "amplitude_g": 0.5, "frequencies_hz": list(freqs),
                                  "dwell_s": res["dwell_s"]})
    plate, modes = modal_plate(scene)
    lay = cell_layout(scene)
    pts = xr.Dataset(coords={"point": np.arange(lay["x"].size), "x": ("point", lay["x"]), "y": ("point", lay["y"]),
                             "patch": ("point", np.zeros(lay["x"].size, int)), "cells": ("point", lay["scale"]),
                             "particle_mass_kg": ("point", lay["scale"] * res["particle_mass_per_cell_kg"])})
    phi_p = point_rows(plate, modes, lay["x"], lay["y"])[:, 0, :]
    sen = scene.sensor_table()
    names = [str(c) for c in sen["channel"].values]
    phi_s = sensor_rows(plate, modes, sen)

    def solve(maps, f):
        sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, maps, f, 0.5, sensor_names=names)
        return sol.frf.values[:, names.index("1Z"), 0]

    T = {"L2": np.array([complex(*t) for t in res["l2_T_1Z"]])}
    for p in map_paths:
        T[p] = solve([surrogate.load_map(0.75) if p == "shipped" else surrogate.read_map(p)], freqs)
    template, insitu = surrogate.load_map(0.75), []
    for line in res["lines"]:
        groups = {}
        for c in line["cells"]:
            groups.setdefault(round(abs(c["x"]), 4), []).append(c)
        g = [[np.mean([c[k] for c in cs]) for k in ("accel_g", "mass_ratio", "damping_ratio")] for cs in groups.values()]
        insitu.append(solve([insitu_map(template, *zip(*g), line["frequency_hz"])], [line["frequency_hz"]])[0])
    T["in-situ D"] = np.array(insitu)
    for k, v in T.items():
        fit = sdof_fit(freqs, v, 515.0)
        print(f"{k:24s} abs(T) {' / '.join(f'{x:.2f}' for x in np.abs(v))}  fit fn {fit[0]:.1f} zeta {fit[1]:.4f}"
              f" +- {fit[2]:.4f}")


def summary(path, t_from, t_to):
    """Per L2 cell group of an `l2` run: mean (mu, kappa) and the wall motion's harmonics 1-4 and
    non-periodic residual (g rms, share of the acceleration power) over [`t_from`, `t_to`] s."""
    with open(path) as fh:
        res = json.load(fh)
    d = np.load(path.replace(".json", ".npz"))
    t = d["t"]
    sel = (t >= t_from) & (t < t_to)
    for i, line in enumerate(res["lines"]):
        f = line["frequency_hz"]
        w = 2 * np.pi * f
        groups = {}
        for c in line["cells"]:
            groups.setdefault(round(abs(c["x"]), 4), []).append(c)
        for key, cs in sorted(groups.items()):
            amps, resid, share = [], [], []
            for c in cs:
                v, tt = d["vel"][sel, c["cell"]], t[sel]
                A = np.stack([np.ones_like(tt)] + [fn(k * w * tt) for k in (1, 2, 3, 4) for fn in (np.cos, np.sin)], 1)
                coef = np.linalg.lstsq(A, v, rcond=None)[0]
                amps.append([np.hypot(coef[2 * k - 1], coef[2 * k]) * k * w / G for k in (1, 2, 3, 4)])
                acc, r = np.gradient(v, tt), np.gradient(v - A @ coef, tt)
                resid.append(np.sqrt(np.mean(r ** 2)) / G)
                share.append(np.mean(r ** 2) / np.var(acc))
            mu = [c["mass_ratio"] for c in cs]
            ka = [c["damping_ratio"] for c in cs]
            print(f"N_rep {res['n_rep']:3d} {f:.0f} Hz |x| {key:.4f} ({len(cs)} cells): mu {np.mean(mu):.3f}"
                  f" +- {np.std(mu, ddof=1) / np.sqrt(len(cs)):.3f} kappa {np.mean(ka):.3f} +- {np.std(ka, ddof=1) / np.sqrt(len(cs)):.3f}"
                  f" | harmonics g {' '.join(f'{x:.2f}' for x in np.mean(amps, axis=0))} | residual {np.mean(resid):.2f} g rms"
                  f" ({100 * np.mean(share):.0f}% of power)")


if __name__ == "__main__":
    warnings.simplefilter("ignore", RuntimeWarning)
    if sys.argv[1] == "l2":
        out = l2_cells(int(sys.argv[2]), float(sys.argv[3]), [float(v) for v in sys.argv[4].split(",")],
                       sys.argv[5].replace(".json", ".npz"))
        with open(sys.argv[5], "w") as fh:
            json.dump(out, fh, indent=1)
        for line in out["lines"]:
            for c in line["cells"]:
                print(f"{line['frequency_hz']:6.1f} cell {c['cell']:2d} ({c['x']:+.3f},{c['y']:+.3f}) G {c['accel_g']:.2f} "
                      f"mu {c['mass_ratio']:.3f} k {c['damping_ratio']:.3f} k_pow {c['damping_ratio_power']:.3f} "
                      f"h2 {c['harmonic_2_over_1']:.3f} h3 {c['harmonic_3_over_1']:.3f} peak {c['peak_over_first']:.2f}")
        print("cpu_s", out["cpu_s"])
    elif sys.argv[1] == "finemap":
        fine_map(sys.argv[2], int(sys.argv[3]), *sys.argv[4:5])
    elif sys.argv[1] == "lines":
        l1_lines([float(v) for v in sys.argv[2].split(",")], sys.argv[3:])
    elif sys.argv[1] == "replay":
        replay(sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6]),
               int(sys.argv[7]), float(sys.argv[8]) if len(sys.argv) > 8 else None)
    elif sys.argv[1] == "layout":
        layout(sys.argv[2], sys.argv[3:])
    elif sys.argv[1] == "history":
        history(float(sys.argv[2]), [float(v) for v in sys.argv[3].split(",")], *[int(v) for v in sys.argv[4:]])
    elif sys.argv[1] == "summary":
        summary(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]))
    elif sys.argv[1] == "probe":
        probe()
    elif sys.argv[1] == "second":
        second_scan(float(sys.argv[2]), float(sys.argv[3]), *[int(v) for v in sys.argv[4:]])
    elif sys.argv[1] == "prescribed":
        prescribed(sys.argv[2], int(sys.argv[3]), [float(v) for v in sys.argv[4].split(",")] if len(sys.argv) > 4 else None,
                   int(sys.argv[5]) if len(sys.argv) > 5 else 0)
    else:
        sys.exit(f"unknown form {sys.argv[1]!r}: see the module docstring")
