"""Single-collision physics of the cell DEM: restitution and energy against the exact law.

Eq 15 with the unclamped Tsuji-Hertz law gives exactly e at every impact speed (the law
is self-similar; checked by a converged ODE solve in DESIGN.md), so the numerical
restitution must equal e up to the integrator's error.
"""

import numpy as np
import pytest

from data import ContactPair
from dem.particles.contact import damping_alpha
from dem.particles import kernels as K
from dem.particles.engine import CellEnsemble, default_contact

R = 1e-3
HALF_H = 25.4e-3 / 2
PHASES = 8


def wall_restitution(speed, dt, e=0.7):
    """Outgoing/incoming speed of one sphere hitting the bottom face, per start phase."""
    contact = default_contact(pw=ContactPair(0.14, e))
    pos = np.zeros((PHASES, 1, 3))
    pos[:, 0, 2] = -HALF_H + R + speed * dt * (5 + np.arange(PHASES) / PHASES)
    ens = CellEnsemble(1, PHASES, contact=contact, dt=dt, gravity=0.0, positions=pos)
    ens.set_velocities(np.tile([0.0, 0.0, -speed], (PHASES, 1, 1)))
    ens.run_prescribed(np.zeros((6 + int(3 * contact.shortest_contact_time(speed) / dt), 6)))
    return ens.velocities()[:, 0, 2] / speed


def pair_restitution(speed, dt, e=0.7):
    """Relative separation/approach speed of two spheres in a head-on collision."""
    contact = default_contact(pp=ContactPair(0.096, e))
    pos = np.zeros((PHASES, 2, 3))
    gap = speed * dt * (5 + np.arange(PHASES) / PHASES)
    pos[:, 0, 2], pos[:, 1, 2] = -(R + gap / 2), R + gap / 2
    ens = CellEnsemble(2, PHASES, contact=contact, dt=dt, gravity=0.0, positions=pos)
    vel = np.zeros((PHASES, 2, 3))
    vel[:, 0, 2], vel[:, 1, 2] = speed / 2, -speed / 2
    ens.set_velocities(vel)
    ens.run_prescribed(np.zeros((6 + int(6 * contact.shortest_contact_time(speed) / dt), 6)))
    v = ens.velocities()
    return (v[:, 1, 2] - v[:, 0, 2]) / speed


@pytest.mark.parametrize("collide", [wall_restitution, pair_restitution], ids=["wall", "pair"])
@pytest.mark.parametrize("speed", [0.01, 0.1])
def test_restitution_equals_e_at_1us(collide, speed):
    ratio = collide(speed, 1e-6) / 0.7
    assert abs(ratio.mean() - 1) < 0.005
    assert np.abs(ratio - 1).max() < 0.015


@pytest.mark.parametrize("collide", [wall_restitution, pair_restitution], ids=["wall", "pair"])
def test_restitution_converges_as_dt_shrinks(collide):
    errors = [np.abs(collide(0.05, dt) / 0.7 - 1).max() for dt in (1e-6, 2.5e-7, 1e-7)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3


def test_strong_damping_needs_a_smaller_step():
    """e = 0.4: the half-step velocity in the damping term costs ~1.5 % at 1 us (the
    error grows with alpha dt / t_c); eq 15 still holds exactly as dt -> 0."""
    coarse = wall_restitution(0.05, 1e-6, e=0.4) / 0.4
    fine = wall_restitution(0.05, 5e-8, e=0.4) / 0.4
    assert np.abs(coarse - 1).max() > 0.01
    assert np.abs(fine - 1).max() < 0.002


def test_alpha_matches_eq15_and_vanishes_at_e1():
    assert damping_alpha(1.0) == 0.0
    ln = np.log(0.7)
    assert damping_alpha(0.7) == pytest.approx(-ln * np.sqrt(5 / (ln**2 + np.pi**2)), rel=1e-14)


def test_elastic_frictionless_cell_conserves_energy():
    """e = 1, mu = 0: ten spheres bouncing in a closed cell under gravity, 2 ms at 50 ns."""
    contact = default_contact(pp=ContactPair(0.0, 1.0), pw=ContactPair(0.0, 1.0))
    ens = CellEnsemble(10, 2, contact=contact, dt=5e-8, seed=3)
    ens.set_velocities(np.random.default_rng(1).normal(0, 0.05, (2, 10, 3)))

    def total():
        e = ens.stored_energy()
        return (e.kinetic + e.rotational + e.potential + e.elastic_normal).values, e.kinetic.values

    e0, k0 = total()
    ens.run_prescribed(np.zeros((40000, 6)))
    e1, _ = total()
    assert (ens.accumulated().max_overlap_ratio > 0).all()  # there were collisions
    assert np.abs((e1 - e0) / k0).max() < 1e-6


@pytest.mark.parametrize("tangential", ["mindlin", "coulomb"])
def test_sliding_sphere_ends_rolling_at_five_sevenths(tangential):
    """A sphere launched sliding on the floor: friction and the eq-6 torque bring it to
    rolling without slip at v = (5/7) v0 (solid sphere), whatever the tangential model."""
    pos = np.zeros((1, 1, 3))
    pos[0, 0, 0], pos[0, 0, 2] = -1.3e-3, -HALF_H + R  # touching the floor
    ens = CellEnsemble(1, 1, contact=default_contact(tangential), positions=pos)
    ens.settle(max_time=0.05)
    ens.set_velocities(np.array([[[0.05, 0.0, 0.0]]]))
    ens.run_prescribed(np.zeros((30000, 6)))
    v = ens.velocities()[0, 0]
    omega_y = ens.ps[0, K.WY, 0]
    assert v[0] / 0.05 == pytest.approx(5 / 7, rel=1e-4)
    assert omega_y * R == pytest.approx(v[0], rel=1e-4)
