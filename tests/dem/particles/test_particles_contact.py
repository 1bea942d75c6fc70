"""Single-collision physics of the cell DEM: restitution and energy against the exact law.

Eq 15 with the unclamped Tsuji-Hertz law gives exactly e at every impact speed (the law
is self-similar; checked by a converged ODE solve in docs/theory.md), so the numerical
restitution must equal e up to the integrator's error.
"""

import math

import numpy as np
import pytest

from hcdamp.data import ContactPair
from hcdamp.dem.particles.contact import contact_time, damping_alpha
from hcdamp.dem.particles import kernels as K
from hcdamp.dem.particles.engine import CellEnsemble, default_contact

R = 1e-3
HALF_H = 25.4e-3 / 2
PHASES = 8


def head_on(kind, speed, dt, pair, phases=PHASES):
    """One collision per cell, the contact starting at `phases` fractions of a step.

    `kind` "pw": a sphere hits the bottom face at `speed` (m/s); "pp": two spheres
    collide head-on at relative speed `speed`.  Returns the velocities (cell, sphere, 3)
    once every contact has ended (no gravity).
    """
    contact = default_contact(pp=pair, pw=pair)
    gap = speed * dt * (5 + np.arange(phases) / phases)  # contact starts 5 + k/phases steps in
    n = 1 if kind == "pw" else 2
    pos = np.zeros((phases, n, 3))
    vel = np.zeros((phases, n, 3))
    if kind == "pw":
        pos[:, 0, 2] = -HALF_H + R + gap
        vel[:, 0, 2] = -speed
    else:
        pos[:, 0, 2], pos[:, 1, 2] = -(R + gap / 2), R + gap / 2
        vel[:, 0, 2], vel[:, 1, 2] = speed / 2, -speed / 2
    ens = CellEnsemble(n, phases, contact=contact, dt=dt, gravity=0.0, positions=pos)
    ens.set_velocities(vel)
    ens.run_prescribed(np.zeros((6 + int(3 * n * contact.shortest_contact_time(speed) / dt), 6)))
    return ens.velocities()


def wall_restitution(speed, dt, e=0.7):
    """Outgoing/incoming speed of one sphere hitting the bottom face, per start phase."""
    return head_on("pw", speed, dt, ContactPair(0.14, e))[:, 0, 2] / speed


def pair_restitution(speed, dt, e=0.7):
    """Relative separation/approach speed of two spheres in a head-on collision."""
    v = head_on("pp", speed, dt, ContactPair(0.096, e))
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


def hurwitz_zeta_m32(theta, shift=16):
    """Hurwitz zeta(-3/2, theta) = "sum_j (j + theta)^(3/2)", theta in (0, 1].

    Shifted by `shift` terms, then the Euler-Maclaurin tail (error < 1e-15)."""
    a = theta + shift
    s = -1.5
    value = -a ** 2.5 / 2.5 + a ** 1.5 / 2 + sum((j + theta) ** 1.5 for j in range(shift))
    for k, b2k in enumerate((1 / 6, -1 / 30, 1 / 42, -1 / 30), start=1):
        value += b2k / math.factorial(2 * k) * math.prod(s + i for i in range(2 * k - 1)) * a ** (-s - 2 * k + 1)
    return value


def onset_error(kind, speed, dt, phases):
    """Leading energy error of one elastic Hertz collision under velocity Verlet.

    The kicks sample the force F = k d^(3/2) at the step times, so over the contact's start
    they add the impulse sum_j F(t_0 + (j + theta) dt) dt, whose difference from the exact
    integral is k v^(3/2) dt^(5/2) zeta(-3/2, theta) (generalised Euler-Maclaurin; theta
    the fraction of a step between the contact's start and the first step inside it); the
    same at the release.  Relative energy error:
    2 k sqrt(v) dt^(5/2) / m* (zeta(-3/2, theta_out) - zeta(-3/2, theta_in)).
    Returns it per start phase of :func:`head_on`, and its coefficient 2 k sqrt(v) / m*.
    """
    contact = default_contact()
    m_eff, r_eff, e_eff, _ = contact.effective(kind)
    coef = 2 * contact.coefficients(kind)["kn"] * math.sqrt(speed) / m_eff
    start = 5 + np.arange(phases) / phases  # contact start, in steps
    end = start + contact_time(m_eff, r_eff, e_eff, speed) / dt
    zeta = np.vectorize(hurwitz_zeta_m32)
    return coef * dt**2.5 * (zeta(end - np.floor(end)) - zeta(np.ceil(start) - start + (start % 1 == 0))), coef


def elastic_energy_error(kind, speed, dt, phases=16):
    """Relative kinetic energy change of one e = 1, mu = 0 collision of :func:`head_on`."""
    v = head_on(kind, speed, dt, ContactPair(0.0, 1.0), phases)
    return (v**2).sum(axis=(1, 2)) / (speed**2 if kind == "pw" else speed**2 / 2) - 1


@pytest.mark.parametrize("kind", ["pw", "pp"])
def test_elastic_collision_energy_error_is_the_hertz_onset_term_of_order_five_halves(kind):
    """e = 1, mu = 0: the energy error of a collision is Verlet's sampling of the
    non-smooth d^(3/2) force where the contact starts and ends (not a bug: no missed
    forces, stale positions or wall terms), of order dt^(5/2) with the predicted
    coefficient and phase pattern; its mean over start phases is far smaller."""
    amplitude = {}
    for dt in (1e-6, 5e-7, 2.5e-7, 1.25e-7):
        err = elastic_energy_error(kind, 0.1, dt)
        pred, coef = onset_error(kind, 0.1, dt, err.size)
        amplitude[dt] = (err @ pred) / (pred @ pred)  # measured / predicted coefficient
        assert np.corrcoef(err, pred)[0, 1] > 0.97
        if dt <= 2.5e-7:
            assert amplitude[dt] == pytest.approx(1, abs=0.05)
            assert np.abs(err - pred).max() < 0.1 * np.abs(pred).max()
            assert abs(err.mean()) < 0.01 * np.abs(err).max()
    order = 2.5 + math.log(amplitude[5e-7] / amplitude[1.25e-7]) / math.log(4)
    assert order == pytest.approx(2.5, abs=0.1)  # not 2: the smooth part's dt^2 cancels over a collision


def test_elastic_frictionless_cell_conserves_energy(rng_seed):
    """e = 1, mu = 0: ten spheres bouncing in a closed cell under gravity, 2 ms.

    dt = 50 ns is where the onset term above (bound 2 k sqrt(v) / m* x 0.0557 dt^(5/2),
    0.0557 the range of zeta(-3/2, .)) stays below 1e-6 per collision for relative speeds
    up to 0.2 m/s (7.7e-7 wall, 5.7e-7 pair); at 1 us it is ~1e-3 at 0.1 m/s."""
    contact = default_contact(pp=ContactPair(0.0, 1.0), pw=ContactPair(0.0, 1.0))
    dt = 5e-8
    for kind in ("pw", "pp"):
        bound = onset_error(kind, 0.2, dt, 1)[1] * 0.0557 * dt**2.5
        assert 1e-7 < bound < 1e-6
    ens = CellEnsemble(10, 2, contact=contact, dt=dt, seed=rng_seed(3))
    ens.set_velocities(np.random.default_rng(rng_seed(1)).normal(0, 0.05, (2, 10, 3)))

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
