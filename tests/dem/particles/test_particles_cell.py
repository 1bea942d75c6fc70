"""Beds of spheres in moving cells: statics, energy balance, containment, bad input."""

import json
import warnings

import numpy as np
from numba import njit
import pytest

from hcdamp.data import ContactPair, ParticleMaterial
from hcdamp.data.errors import InputError
from hcdamp.dem.particles.cell import CellGeometry
from hcdamp.dem.particles.contact import ContactModel
from hcdamp.dem.particles.engine import CellEnsemble, check_time_step, default_contact
from hcdamp.dem.particles.kernels import step_cells, wall_normals
from hcdamp.dem.particles.packing import deposit, particles_for_fill
from hcdamp.dem.particles.response import cell_response
from hcdamp.validation.cli import main

G = 9.81


@pytest.fixture(scope="module")
def settled(rng_seed):
    ens = CellEnsemble(36, 2, seed=rng_seed(1))
    ens.settle()
    return ens


def mean_reaction(ens, kin_row, nsteps=2000):
    return ens.run_prescribed(np.tile(kin_row, (nsteps, 1))).mean(axis=0)


def test_fill_fraction_counts_follow_the_paper():
    assert [particles_for_fill(f) for f in (0.5, 0.639, 0.75, 0.861, 0.944, 1.0)] == [18, 23, 27, 31, 34, 36]


def test_settled_bed_carries_its_weight_and_moment(settled):
    ens = settled.copy()
    top = ens.positions()[:, :, 2].max(axis=1) + ens.contact.radius + ens.geometry.half_height
    assert ((top > 15e-3) & (top < 18.5e-3)).all()  # docs/theory.md: 36 spheres settle to ~17 mm
    weight = 36 * ens.contact.mass * G
    react = mean_reaction(ens, np.zeros(6))
    pos = ens.positions()
    np.testing.assert_allclose(react[:, 0], -weight, rtol=2e-3)
    # moments of the wall reactions about the centre equal the weights' moments
    # (tolerance: 0.5 % of weight x inradius, the creep of a bed settled for 20 ms)
    tol = 5e-3 * weight * ens.geometry.inradius
    np.testing.assert_allclose(react[:, 1], -ens.contact.mass * G * pos[:, :, 1].sum(1), atol=tol)
    np.testing.assert_allclose(react[:, 2], ens.contact.mass * G * pos[:, :, 0].sum(1), atol=tol)


def test_tilted_cell_bed_still_carries_weight_and_moment(settled):
    """Slopes dw/dx = 0.05, dw/dy = -0.03 reached slowly: the walls still carry the weight and its
    moment, and the bed holds in the cell frame (the slope, 2.9 deg, is below the friction angle,
    atan 0.096 = 5.5 deg; only spheres on top keep rolling)."""
    ens = settled.copy()
    n = 20000
    ramp = np.linspace(0, 1, n)
    kin = np.zeros((n, 6))
    kin[:, 1], kin[:, 2] = 0.05 * ramp, -0.03 * ramp
    kin[:, 4], kin[:, 5] = 0.05 / (n * ens.dt), -0.03 / (n * ens.dt)
    x0 = ens.positions()[:, :, 0].mean()
    ens.run_prescribed(kin)
    ens.settle(max_time=0.05)
    react = mean_reaction(ens, kin[-1] * [1, 1, 1, 0, 0, 0], nsteps=5000)
    pos = ens.positions()
    weight = 36 * ens.contact.mass * G
    np.testing.assert_allclose(react[:, 0], -weight, rtol=1e-2)
    # 1 % of weight x inradius: a few spheres on top keep rolling (no rolling resistance);
    # a wrong rotation convention would be off by twice the moment (~7e-7 N m)
    tol = 1e-2 * weight * ens.geometry.inradius
    np.testing.assert_allclose(react[:, 1], -ens.contact.mass * G * pos[:, :, 1].sum(1), atol=tol)
    np.testing.assert_allclose(react[:, 2], ens.contact.mass * G * pos[:, :, 0].sum(1), atol=tol)
    # frame convention: cell-frame x = x - (theta x p)_x = x + dw/dx z (dw/dx > 0 lowers the -x
    # side; the bottom of the cell itself moves to +x).  The bed's shift in that frame is a
    # chaotic creep of some 10 um either way (packing seeds 1 and 1001: -6.9 and +14 um), so only
    # its size is asserted: below a quarter of dw/dx |z_mean| (z from the cell centre, ~-4.3 mm:
    # 54 um); the opposite convention would put it at 2 dw/dx |z_mean| (~430 um).  (It used to
    # assert a downhill creep: one chaotic trajectory, uphill for another packing.)
    shift = (pos[:, :, 0] + 0.05 * pos[:, :, 2]).mean() - x0
    assert abs(shift) < 0.25 * 0.05 * abs(pos[:, :, 2].mean()), f"bed shifted {shift * 1e6:.1f} um in the cell frame"


def test_wall_normals_follow_the_corrected_plane_equations():
    sx, sy = 0.01, -0.02
    n = wall_normals(sx, sy)
    # eq 7 with tilt: z - x sx - y sy; eqs 8-10 (eq 10 with the minus sign)
    ref = np.array([[-sx, -sy, 1], [0, 1, sy], [np.sqrt(3) / 2, 0.5, np.sqrt(3) / 2 * sx + 0.5 * sy],
                    [np.sqrt(3) / 2, -0.5, np.sqrt(3) / 2 * sx - 0.5 * sy]])
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    np.testing.assert_allclose(n[0::2], ref, atol=1e-15)
    np.testing.assert_allclose(n[1::2], -ref, atol=1e-15)


def _stored(ens):
    """Energy stored in each cell's bed (kinetic, rotational, potential, elastic normal), J."""
    e = ens.stored_energy()
    return (e.kinetic + e.rotational + e.potential + e.elastic_normal).values


@pytest.mark.parametrize("column", [0, 1, 2], ids=["translate", "rotate-x-slope", "rotate-y-slope"])
def test_moving_elastic_cell_balances_wall_work(column, rng_seed):
    """e = 1, mu = 0: the work of the moving walls is the bed's energy change (2e-3 at 1 us:
    the per-collision onset error of Verlet, and for 0.02 rad rotations the O(theta^2) of
    the small-rotation wall kinematics), for translation and for both rotations."""
    contact = default_contact(pp=ContactPair(0.0, 1.0), pw=ContactPair(0.0, 1.0))
    ens = CellEnsemble(20, 1, contact=contact, seed=rng_seed(4))
    ens.settle()
    n, omega, amp = 30000, 2 * np.pi * 200, (1e-4, 0.02, 0.02)[column]
    t = np.arange(1, n + 1) * ens.dt
    kin = np.zeros((n, 6))
    kin[:, column] = amp * np.sin(omega * t)
    kin[:, column + 3] = amp * omega * np.cos(omega * (t - ens.dt / 2))
    e0 = _stored(ens)
    ens.run_prescribed(kin)
    e1 = _stored(ens)
    work = ens.accumulated().wall_work.values
    assert abs(work[0]) > 1e-7
    np.testing.assert_allclose(e1 - e0, work, rtol=2e-3)


def test_translating_cell_wall_work_is_what_the_kicks_receive(rng_seed):
    """The wall work is accumulated with the loads of both ends of a step (trapezoid), as
    Verlet's two half kicks receive them: the balance of an elastic bed in a translating
    cell then converges to 1e-6 (125 ns, 10 ms); the end-of-step loads alone leave 4e-5."""
    contact = default_contact(pp=ContactPair(0.0, 1.0), pw=ContactPair(0.0, 1.0))
    base = CellEnsemble(20, 4, contact=contact, seed=rng_seed(4))
    base.settle()
    dt = 1.25e-7
    ens = CellEnsemble(20, 4, contact=contact, positions=base.positions(), dt=dt)
    t = np.arange(1, 80001) * dt
    omega = 2 * np.pi * 200
    kin = np.zeros((t.size, 6))
    kin[:, 0] = 1e-4 * np.sin(omega * t)
    kin[:, 3] = 1e-4 * omega * np.cos(omega * (t - dt / 2))
    e0 = _stored(ens)
    ens.run_prescribed(kin)
    e1 = _stored(ens)
    work = ens.accumulated().wall_work.values
    assert (np.abs(work) > 5e-7).all()
    np.testing.assert_allclose(e1 - e0, work, rtol=1e-5)


def test_dissipative_cell_energy_balance(rng_seed):
    """5 g, 160 Hz, Table 2 contacts: wall work = dissipation + energy change within 3 %."""
    ds = cell_response(0.5, 160, 5.0, duration_s=0.05, cells=2, warmup_cycles=2, seed=rng_seed(0))
    assert ds.energy_balance_error < 0.03
    assert float(ds.power_normal_damping_w) > 0 and float(ds.power_friction_w) > 0


def test_no_particle_leaves_its_cell_at_50g(rng_seed):
    contact = default_contact()
    ens = CellEnsemble(36, 2, contact=contact, impact_speed=1.0, seed=rng_seed(2))
    ens.settle()
    omega = 2 * np.pi * 160
    amp = 50 * G / omega**2
    normals = wall_normals(0.0, 0.0)
    h = np.array([ens.geometry.half_height] * 2 + [ens.geometry.inradius] * 6)
    for _ in range(10):  # 10 cycles, checked every cycle
        ens.run_harmonic(amp, omega, 6250)
        ens.check_health()
        pos = ens.positions()
        rel = pos - [0.0, 0.0, amp * np.sin(omega * ens.step_count * ens.dt)]
        dist = h + np.einsum("wk,cpk->cpw", normals, rel)
        assert dist.min() > 0.9 * contact.radius
    assert ens.accumulated().max_overlap_ratio.max() < 0.02


def test_low_acceleration_bed_moves_as_a_rigid_mass(rng_seed):
    """Below 1 g the bed never lifts off: m_eq = particle mass, little dissipation (micro-slip)."""
    ds = cell_response(1.0, 160, 0.5, duration_s=0.05, cells=2, warmup_cycles=2, seed=rng_seed(0))
    # within 3 %: the Hertzian bed is itself a spring (its own resonance near 1.5 kHz adds ~1 %)
    assert float(ds.equivalent_mass_kg) == pytest.approx(ds.attrs["particle_mass_kg"], rel=0.03)
    # dissipation below 5 % of the peak kinetic power m a v / 2 (a 5 g bed dissipates ~25 %)
    omega = 2 * np.pi * 160
    assert float(ds.power_w) < 0.05 * ds.attrs["particle_mass_kg"] * (0.5 * G) ** 2 / (2 * omega)


def test_deposition_has_no_overlap_and_refuses_what_cannot_fit(rng_seed):
    geom = CellGeometry()
    pos = deposit(36, geom, 1e-3, np.random.default_rng(rng_seed(0)))
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(36)
    assert d.min() >= 2e-3
    assert pos[:, 2].max() < geom.half_height - 1e-3
    with pytest.raises(InputError, match="do not fit"):
        deposit(80, geom, 1e-3, np.random.default_rng(rng_seed(0)))
    with pytest.raises(InputError, match="does not fit"):
        CellEnsemble(1, 1, geometry=CellGeometry(inscribed_diameter_m=1.5e-3))


@pytest.mark.parametrize("fill", [0.0, -0.5, 1.01, float("nan"), 0.01])
def test_bad_fill_is_refused(fill):
    with pytest.raises(InputError):
        particles_for_fill(fill)


def test_bad_materials_and_geometry_are_refused():
    acrylic = default_contact().particle
    with pytest.raises(InputError):
        CellGeometry(height_m=0.0)
    with pytest.raises(InputError):
        CellGeometry(inscribed_diameter_m=-1.0)
    with pytest.raises(InputError):
        ContactPair(0.1, 0.0)
    with pytest.raises(InputError):
        ContactPair(0.1, 1.2)
    bad = object.__new__(ParticleMaterial)
    object.__setattr__(bad, "__dict__", dict(acrylic.__dict__, youngs_modulus_pa=0.0))
    with pytest.raises(InputError, match="youngs_modulus"):
        ContactModel(particle=bad, wall=acrylic, pp=ContactPair(0.1, 0.7), pw=ContactPair(0.1, 0.7))
    with pytest.raises(InputError, match="radius"):
        ContactModel(particle=ParticleMaterial("a", 1000.0, 1e9, 0.3), wall=acrylic,
                     pp=ContactPair(0.1, 0.7), pw=ContactPair(0.1, 0.7))


def test_time_step_limits_are_enforced_loudly():
    contact = default_contact()
    with pytest.raises(InputError, match="stable limit"):
        check_time_step(5e-6, contact, 0.1)
    with pytest.raises(InputError, match="stable limit"):  # 1 us is too coarse for 5 m/s impacts
        check_time_step(1e-6, contact, 5.0)
    with pytest.warns(RuntimeWarning, match="Rayleigh"):
        check_time_step(1.5e-6, contact, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_time_step(1e-6, contact, 0.1)


def test_unstable_time_step_blows_up_loudly():
    """Forced past the limit (20 us at 50 g), the run stops with an error, not garbage."""
    with pytest.warns(RuntimeWarning, match="stable limit"):
        ens = CellEnsemble(36, 1, dt=2e-5, impact_speed=1.0, allow_unstable_dt=True)
    omega = 2 * np.pi * 160
    with pytest.raises(FloatingPointError):
        for _ in range(20):
            ens.run_harmonic(50 * G / omega**2, omega, 300)
            ens.check_health()


def test_nan_motion_is_refused(settled):
    ens = settled.copy()
    kin = np.zeros((10, 6))
    kin[3, 0] = np.nan
    with pytest.raises(InputError, match="finite"):
        ens.run_prescribed(kin)
    with pytest.raises(InputError, match="finite"):
        ens.step(np.full((2, 6), np.nan))
    with pytest.raises(InputError):
        cell_response(0.5, 160, float("nan"), duration_s=0.01, cells=1)


def test_cli_cell_json(capsys):
    status = main(["cell", "--fill", "0.5", "--frequency", "160", "--accel", "5", "--duration", "0.02",
                   "--cells", "2", "--warmup", "1", "--json"])
    assert status == 0
    out = json.loads(capsys.readouterr().out)
    assert out["particles_per_cell"] == 18
    for key in ("power_w", "power_ci_w", "particle_steps_per_s", "equivalent_mass_kg",
                "equivalent_damping_n_s_per_m", "power_normal_damping_w", "power_friction_w"):
        assert key in out
    assert out["power_w"] > 0 and out["cells"] == 2 and out["cycles"] == 3


@pytest.mark.parametrize("argv", [
    ["--fill", "0", "--frequency", "160", "--accel", "5"],
    ["--fill", "1.5", "--frequency", "160", "--accel", "5"],
    ["--fill", "0.5", "--frequency", "160", "--accel", "nan"],
    ["--fill", "0.5", "--frequency", "-160", "--accel", "5"],
    ["--fill", "0.5", "--frequency", "160", "--accel", "5", "--dt", "1e-5"],
    ["--fill", "0.5", "--frequency", "160", "--accel", "5", "--cells", "0"],
])
def test_cli_bad_input_exits_2_with_one_line(argv, capsys):
    status = main(["cell", *argv, "--duration", "0.01", "--json"])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1


@njit(cache=True)
def _coupled_loop(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction, nsteps, dt, out):
    """What the coupled transient does: call the step from njit code, read the reactions."""
    for s in range(nsteps):
        step_cells(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)
        out[s] = reaction[:, 0].sum()


def test_step_is_callable_from_njit_and_matches_the_driver(settled):
    """Coupling contract: step_cells from another njit function gives bit-identical
    results to the library's own driver (same state, same wall motion)."""
    a, b = settled.copy(), settled.copy()
    kin = np.zeros((500, 6))
    kin[:, 0] = 1e-5
    ref = b.run_prescribed(kin)[:, :, 0].sum(axis=1)
    a.kin[:] = kin[0]
    out = np.zeros(500)
    _coupled_loop(*a.arrays(), 500, a.dt, out)
    np.testing.assert_array_equal(out, ref)
    np.testing.assert_array_equal(a.ps, b.ps)


def test_run_in_leaves_a_settled_bed_that_carries_its_weight(settled):
    """After the run-in (2 g, 250 Hz) the bed is at rest again: the walls carry its weight
    (same 2e-3 as a fresh bed), the clock restarts, and zero cycles change nothing."""
    ens = settled.copy()
    ens.run_in(2.0, 250.0, 20)
    assert ens.step_count == 0
    e = ens.stored_energy()
    assert float((e.kinetic + e.rotational).max()) < 1e-4 * 36 * ens.contact.mass * G * ens.contact.radius
    react = mean_reaction(ens, np.zeros(6))
    np.testing.assert_allclose(react[:, 0], -36 * ens.contact.mass * G, rtol=2e-3)
    same = settled.copy()
    same.run_in(2.0, 250.0, 0)
    np.testing.assert_array_equal(same.ps, settled.ps)
    for bad in ((2.0, 250.0, -1), (2.0, 250.0, 1.5), (0.0, 250.0, 10), (2.0, -1.0, 10)):
        with pytest.raises(InputError, match="run-in"):
            settled.copy().run_in(*bad)
