"""L1 with the cells' second harmonic: the force harmonics are measured right, the two-harmonic
balance reduces to the single-harmonic one without a second harmonic, its solutions are fixed
points, the shipped map agrees with the single-harmonic map where they overlap, failures are loud."""

import warnings

import numpy as np
import pytest
import xarray as xr

from hcdamp.dem.coupling import harmonic, second_harmonic, two_harmonic
from hcdamp.dem.coupling.scene import G
from hcdamp.dem.coupling.surrogate import DescribingFunction, load_map

F = np.arange(120.0, 300.01, 2.0)


def _map_2h(d1_change=lambda a, r, p: 0.0 * a, nu=lambda a, r, p: 0.0 * a, ratio=(0.0, 0.5, 1.0, 1.5)):
    """A two-harmonic map of analytic functions of (|a1| g, |z|, arg z) (no frequency dependence)."""
    acc = np.array([0.3, 1.0, 2.0, 4.0, 8.0, 30.0])
    ph = 2 * np.pi * np.arange(8) / 8
    A, R, P = np.meshgrid(acc, np.asarray(ratio), ph, indexing="ij")
    dz = d1_change(A, R, P) + 0j
    nz = nu(A, R, P) + 0j
    dims = ("accel", "frequency", "ratio", "phase")

    def field(v):
        return (dims, np.repeat(v[:, None], 2, axis=1))

    return xr.Dataset(
        {"mass_ratio": field(dz.real), "damping_ratio": field(-dz.imag), "nu_real": field(nz.real),
         "nu_imag": field(nz.imag)},
        coords={"accel": acc, "frequency": [100.0, 1000.0], "ratio": list(ratio), "phase": ph},
        attrs={"schema": second_harmonic.SCHEMA, "schema_version": second_harmonic.SCHEMA_VERSION,
               "particle_mass_per_cell_kg": 27 * 6.0e-6},
    )


def test_wall_motion_and_force_harmonics_round_trip():
    """The kinematics rows integrate to the requested acceleration; the projections return the harmonics."""
    f, dt = 400.0, 1e-6
    w = 2 * np.pi * f
    t = np.arange(1, 10 * 2500 + 1) * dt
    a1, a2 = 3.0 * np.exp(0.4j), 2.0 * np.exp(-1.1j)
    kin = second_harmonic.wall_motion((a1, a2), w, t, dt)
    acc = np.diff(kin[:, 0], 2) / dt**2
    want = (a1 * np.exp(1j * w * t[1:-1]) + a2 * np.exp(2j * w * t[1:-1])).real
    np.testing.assert_allclose(acc, want, atol=1e-3 * abs(a1))
    vel = np.diff(kin[:, 0]) / dt  # the velocity row is the one between the displacement rows
    np.testing.assert_allclose(kin[1:, 3], vel, atol=1e-6 * abs(a1) / w)
    F1, F2 = 0.7 * np.exp(1.3j), 0.2 * np.exp(-0.5j)
    fz = (-1.0 + (F1 * np.exp(1j * w * t) + F2 * np.exp(2j * w * t)).real + 0.05 * np.cos(3 * w * t))[:, None]
    g1, g2 = second_harmonic.harmonics_of_force(fz, t, w, dt)
    assert abs(g1[0] - F1) < 1e-6 and abs(g2[0] - F2) < 1e-6


def test_a_bed_at_rest_moves_with_its_walls_at_both_harmonics(rng_seed):
    """Known answer: below 1 g in total and well below the bed's contact resonance (a resting bed
    has mu 1.05, kappa 0.07 at 500 Hz: shipped map) the bed is rigid, F = -m a, so d1 = 1 and nu = z."""
    from hcdamp.dem.coupling.surrogate import _settled_cells, particle_mass_kg

    grid = second_harmonic.SecondHarmonicGrid(cells=3, cycles=4, discard_cycles=2, run_in_cycles=0,
                                              seed=rng_seed(0))
    ens = _settled_cells(27, "acrylic", "coulomb", grid, impact_speed=0.1)
    z = 0.5 * np.exp(1.0j)
    res = second_harmonic._point((ens, 100.0, 0.4, z, grid, 27 * particle_mass_kg("acrylic")))
    np.testing.assert_allclose(res["d1"], 1.0, atol=0.03)
    np.testing.assert_allclose(res["nu"], z, atol=0.03)


def test_without_a_second_harmonic_the_balance_is_the_single_harmonic_one(small_scene, small_plate, synthetic_map,
                                                                          rows):
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    maps = [synthetic_map()]
    sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, maps, F)
    out = two_harmonic.refine(sol, modes, phi_p, phi_s, maps, [_map_2h()])
    # both solved to their tolerances (the single-harmonic one: 1e-6 on log|a|)
    np.testing.assert_allclose(out.frf.values, sol.frf.values, rtol=2e-5)
    np.testing.assert_allclose(out.cell_accel.values, sol.cell_accel.values, rtol=2e-5)
    assert np.abs(out.frf_2h.values).max() == 0.0 and out.converged.all() and out.attrs["harmonics"] == 2


def test_two_harmonic_solution_is_a_fixed_point(small_scene, small_plate, synthetic_map, rows):
    """Recompute both harmonics from the returned amplitudes and phases: the balance must close."""
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    maps = [synthetic_map()]
    flying = lambda a: np.clip(a - 1.0, 0.0, 1.0)  # noqa: E731 - zero for a bed at rest
    m2 = _map_2h(d1_change=lambda a, r, p: -0.3 * flying(a) * r * (np.cos(p) + 0.5j * np.sin(p)),
                 nu=lambda a, r, p: flying(a) * (0.4 - 0.3j + 0.2 * r * np.exp(1j * p)))
    sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, maps, F)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # inside both maps
        out = two_harmonic.refine(sol, modes, phi_p, phi_s, maps, [m2])
    assert out.converged.all()
    assert np.abs(out.frf_2h.values).max() > 0.05  # a real second harmonic, not a trivial case
    mass = pts.particle_mass_kg.values
    u, z = out.cell_accel.values, out.cell_z.values
    base, _ = DescribingFunction(maps[0]).dynamic_mass_ratio(u, F[:, None])
    change, nu = second_harmonic.SecondHarmonicFunction(m2)(u, F[:, None], z)
    np.testing.assert_allclose(out.dynamic_mass.values, mass * (base + change), rtol=1e-9, atol=1e-12)
    w = 2 * np.pi * F
    _, G1, a0 = harmonic.plate_receptance(modes, phi_p, w, 0.5 * G)
    _, G2, _ = harmonic.plate_receptance(modes, phi_p, 2 * w)
    a1 = harmonic.linear_points(G1, out.dynamic_mass.values, a0)
    np.testing.assert_allclose(np.abs(a1) / G, u, rtol=1e-5)
    a2 = np.einsum("fij,fj->fi", G2, mass * nu * a1**2 / np.abs(a1))
    np.testing.assert_allclose(np.abs(a2) / G, out.cell_accel_2h.values, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(a2 * np.abs(a1) / a1**2, z, rtol=1e-4, atol=1e-6)


def test_leaving_the_two_harmonic_map_is_loud(small_scene, small_plate, synthetic_map, rows):
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    maps = [synthetic_map()]
    sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, maps, F, base_accel_g=2.0)
    big = _map_2h(nu=lambda a, r, p: 30.0 + 0 * a, ratio=(0.0, 0.2))  # a second harmonic far beyond |z| = 0.2
    with pytest.warns(RuntimeWarning, match="where the bed can fly, beyond the two-harmonic map"):
        two_harmonic.refine(sol, modes, phi_p, phi_s, maps, [big])
    strong = _map_2h(d1_change=lambda a, r, p: -0.3 * np.clip(a - 1.0, 0.0, 1.0) * r * np.cos(p),
                     nu=lambda a, r, p: np.clip(a - 1.0, 0.0, 1.0) * (0.4 - 0.3j) + 0 * r)  # needs iterations
    with pytest.warns(RuntimeWarning, match="two-harmonic balance did not converge"):
        out = two_harmonic.refine(sol, modes, phi_p, phi_s, maps, [strong], max_iter=0)
    assert not out.converged.all()
    few = modes.isel(mode=modes.frequency.values < 1.5 * F.max())
    sol_few = harmonic.harmonic_balance(few, phi_p[:, :few.sizes["mode"]], phi_s[:, :few.sizes["mode"]], pts,
                                        maps, F)
    with pytest.warns(RuntimeWarning, match="below twice the top"):
        two_harmonic.refine(sol_few, few, phi_p[:, :few.sizes["mode"]], phi_s[:, :few.sizes["mode"]], maps,
                            [_map_2h()])


@pytest.mark.parametrize("fill", [0.5, 0.75, 0.861])
def test_shipped_map_agrees_with_the_single_harmonic_map_without_a_second_harmonic(fill):
    """Same fill, material and run-in protocol, independent runs (another motion phase, no blocks): at
    z = 0 the two maps must agree within 0.05 (the single-harmonic map's interpolation, 250-500 Hz at
    400 Hz) plus two standard errors of the two-harmonic point, above lift-off (> 1 g).  At 1 g the
    bed sits on its lift-off threshold (86.1%, 400 Hz: kappa 0.19 against the interpolated 0.34); below
    it, at 800 Hz the resting bed is near its contact resonance, where the single-harmonic map's 625
    and 1000 Hz columns (mu 1.15 and 0.96 at 0.7 g, 75%) interpolate worst."""
    m2 = second_harmonic.load_map(fill)
    m2 = m2.isel(accel=m2.accel.values > 1.0)
    fn = DescribingFunction(load_map(fill))
    a = m2.accel.values
    for j, f in enumerate(m2.frequency.values):
        at = m2.isel(frequency=j, ratio=0, phase=0)
        d1, _ = fn.dynamic_mass_ratio(a, f)
        for name, mine, theirs in (("mass_ratio", at.mass_ratio.values, d1.real),
                                   ("damping_ratio", at.damping_ratio.values, -d1.imag)):
            allowed = 0.05 + 2 * at[f"{name}_se"].values
            assert np.all(np.abs(mine - theirs) < allowed), (f, name, mine, theirs, allowed)


def test_shipped_map_is_the_default_grid(tmp_path, monkeypatch):
    """The shipped map was regenerated with :data:`second_harmonic.DEFAULT_GRID`; the cache goes first."""
    from dataclasses import asdict

    monkeypatch.setenv("HCDAMP_CACHE", str(tmp_path))
    for fill in (0.5, 0.75, 0.861):
        shipped = second_harmonic.load_map(fill)
        grid = {k[5:]: (v.tolist() if hasattr(v, "tolist") else v) for k, v in shipped.attrs.items()
                if k.startswith("grid_")}
        default = asdict(second_harmonic.DEFAULT_GRID)
        assert grid == {k: (list(v) if isinstance(v, tuple) else v) for k, v in default.items()}, fill
    mine = _map_2h()
    second_harmonic.write_map(mine, tmp_path / "maps" / second_harmonic.map_filename_2h(27))
    assert second_harmonic.load_map(0.75).sizes["accel"] == mine.sizes["accel"]


def test_shipped_map_second_harmonic_in_phase_lowers_the_damping():
    """The physics behind L1's (3,1) correction: at 400 Hz and 1.7-2.2 g (the cells on (3,1)'s flank), a
    wall second harmonic as large as the first lowers kappa by more than 0.1 (2 standard errors) in phase
    (arg z = 0) and raises mu, and kappa depends on the phase by more than 0.15.  An independent
    run at 452 Hz, 2.2 g gave kappa 0.68 -> 0.44 and mu 0.34 -> 0.55 (BENCHMARKS.md, session 5)."""
    m2 = second_harmonic.load_map(0.75).sel(frequency=400.0)
    r1 = int(np.flatnonzero(np.isclose(m2.ratio.values, 1.0))[0])
    for acc in (1.7, 2.2):
        at = m2.sel(accel=acc)
        kappa, mu = at.damping_ratio.values, at.mass_ratio.values
        assert kappa[0, 0] - kappa[r1, 0] > 0.1 and mu[r1, 0] - mu[0, 0] > 0.1, (acc, kappa, mu)
        assert np.ptp(kappa[r1]) > 0.15, (acc, kappa[r1])


def test_bad_input(monkeypatch, tmp_path):
    from hcdamp.data.errors import InputError

    monkeypatch.setenv("HCDAMP_CACHE", str(tmp_path))
    with pytest.raises(InputError, match="ratio must start at 0"):
        second_harmonic.SecondHarmonicGrid(ratio=(0.5, 1.0))
    with pytest.raises(InputError, match="at least 3 phases"):
        second_harmonic.SecondHarmonicGrid(phases=2)
    bad = _map_2h()
    bad["nu_real"][0, 0, 0, 0] = np.nan
    with pytest.raises(InputError, match="non-finite"):
        second_harmonic.SecondHarmonicFunction(bad)
    with pytest.raises(InputError, match="not a two-harmonic"):
        second_harmonic.SecondHarmonicFunction(bad.assign_attrs(schema="describing_function"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InputError, match="no two-harmonic map"):
            second_harmonic.load_map(0.639)  # not shipped


def test_cli_builds_a_two_harmonic_map(tmp_path, capsys):
    import json

    from hcdamp.validation.cli import main

    out = tmp_path / "m2.h5"
    assert main(["surrogate", "build", "--harmonics", "2", "--quick", "--fill", "0.75", "--workers", "1",
                 "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["maps"][0]["harmonics"] == 2
    ds = second_harmonic.read_map(out)
    assert ds.sizes == {"accel": 2, "frequency": 2, "ratio": 2, "phase": 3}
    # at z = 0 every phase is the same run
    assert np.ptp(ds.damping_ratio.values[:, :, 0, :], axis=-1).max() == 0.0


#: L2 reference on the low flank of (3,1), 75% centre fill, run-in beds: N_rep 16, 12 stepped-sine lines
#: of 0.1 s (``tests/bench/bench_l1_l2_modes.py /tmp/xv4 16 --modes "(3,1)"``, 225 CPU-s; BENCHMARKS.md,
#: sessions 4-5): the one-mode fit's damping at 1Z and 1Z's second-harmonic ratio |a2/a1| per line.
L2_31_LINES_HZ = (431.0, 441.6, 452.3, 462.9, 473.5, 484.2, 494.8, 505.5, 516.1, 526.7, 537.4, 548.0)
L2_31_ZETA_1Z = 0.0678  # +- 0.0045 (1 sigma of the fit)
L2_31_SECOND_HARMONIC_1Z = (0.16, 0.68, 1.14, 0.90, 0.78, 0.69, 0.63, 0.50, 0.44, 0.50, 0.41, 0.25)


def test_two_harmonics_bring_l1_to_l2_on_the_31_flank():
    """Issue 7's cross-validation where the single harmonic breaks: 2f of (3,1)'s low flank falls on
    (3,3).  Single-harmonic L1 over-damps (3,1) by more than 10% (it measured +19%); with the second
    harmonic, L1's damping is within 10% of L2's and its 1Z second harmonic follows L2's line by line
    within 0.15."""
    from hcdamp.dem.coupling.modal import modal_plate
    from hcdamp.validation.studies.simulator_tradeoff import mode1_scene, sdof_fit

    scene = mode1_scene(16, 1.0, 0.1, L2_31_LINES_HZ)  # the bench's scene: modes to twice the top line
    pm = modal_plate(scene)
    f = np.asarray(L2_31_LINES_HZ)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="(2 retained modes|no retained mode|mode .*resonance)")
        one, _ = harmonic.solve_scene(scene, frequency_hz=f, plate_and_modes=pm)
        two, _ = harmonic.solve_scene(scene, frequency_hz=f, plate_and_modes=pm, harmonics=2)
    zeta = {k: sdof_fit(f, s.frf.sel(response="1Z").values[:, 0], 517.0)[1] for k, s in (("one", one), ("two", two))}
    assert zeta["one"] / L2_31_ZETA_1Z - 1 > 0.10, zeta
    assert abs(zeta["two"] / L2_31_ZETA_1Z - 1) < 0.10, zeta
    ratio = np.abs(two.frf_2h.sel(response="1Z").values[:, 0]) / np.abs(two.frf.sel(response="1Z").values[:, 0])
    np.testing.assert_allclose(ratio, L2_31_SECOND_HARMONIC_1Z, atol=0.15)
