"""Warm-started Aberth roots (ema.polyroots) against the companion-matrix eigenvalues."""

import numpy as np
import pytest

from hcdamp.ema import lscf, polyroots, synth


def _paired_error(found, reference):
    """Largest relative distance from each reference root to its nearest found root, and back."""
    d = np.abs(found[:, None] - reference[None, :]) / np.maximum(np.abs(reference[None, :]), 1e-300)
    return max(d.min(axis=0).max(), d.min(axis=1).max())


def _lscf_like_sequence(max_degree, seed):
    """Monic real polynomials of degree 1..max_degree: a fixed set of lightly damped 'physical' roots near the
    unit circle that persists from order to order, plus order-dependent 'noise' roots anywhere in 0.3 < |z| < 2."""
    rng = np.random.default_rng(seed)
    physical = 0.98 * np.exp(1j * np.array([0.4, 1.1, 1.25, 2.3]))
    polys, exact = [], []
    for n in range(1, max_degree + 1):
        roots = list(np.r_[physical, physical.conj()][: 2 * min(4, n // 2)])
        while len(roots) + 2 <= n:
            z = rng.uniform(0.3, 2.0) * np.exp(1j * rng.uniform(0.05, np.pi - 0.05))
            roots += [z, z.conj()]
        if len(roots) < n:
            roots.append(rng.uniform(-1.5, 1.5))
        polys.append(np.poly(roots).real[::-1][:-1].copy())  # a_0 .. a_{n-1}
        exact.append(np.array(roots, dtype=complex))
    return polys, exact


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sequence_as_accurate_as_companion_eigenvalues(seed, rng_seed):
    """Every order 1..60 (odd degrees with a real root included): the roots the coefficients were made from are
    found to within 1e-11 relative or 10x numpy's companion eigenvalues' error (the coefficients, rounded, are
    ill-conditioned up to ~1e-9 at degree 60)."""
    polys, exact = _lscf_like_sequence(60, rng_seed(seed))
    for a, z, true in zip(polys, polyroots.roots_sequence(polys), exact):
        assert z.size == a.size
        assert _paired_error(z, true) <= max(1e-11, 10 * _paired_error(polyroots.companion_roots(a), true))


def test_step_two_and_degree_decrease():
    """Orders 2, 4, …, 40, then back down to 10: still every root."""
    polys, exact = _lscf_like_sequence(40, 5)
    seq, true = polys[1::2] + [polys[9]], exact[1::2] + [exact[9]]
    for a, z, t in zip(seq, polyroots.roots_sequence(seq), true):
        assert _paired_error(z, t) <= max(1e-11, 10 * _paired_error(polyroots.companion_roots(a), t))


def test_double_root_to_half_precision():
    """A double root (z − 0.5)² (z² + 1) is found to ~√eps, as by any root finder."""
    a = np.poly([0.5, 0.5, 1j, -1j]).real[::-1][:-1].copy()
    (z,) = polyroots.roots_sequence([a])
    assert np.sort(np.abs(z - 0.5))[:2].max() < 1e-6
    assert np.min(np.abs(z - 1j)) < 1e-12


def test_no_convergence_falls_back_to_companion():
    """Two sweeps from a cold start cannot converge at degree 50: the companion eigenvalues are returned."""
    a = _lscf_like_sequence(50, 3)[0][-1]
    assert polyroots._aberth(a, polyroots._extra_guesses(a, [], a.size), 2) == -1
    (z,) = polyroots.roots_sequence([a], max_sweeps=2)
    assert np.array_equal(z, polyroots.companion_roots(a))


def test_lscf_poles_equal_companion_path(modes, monkeypatch, rng_seed):
    """The stabilization diagram of noisy FRFs (13 outputs, orders 2..120): every pole of every order is the
    companion eigenvalue's to 1e-9 relative — the warm start changes the cost, not the diagram."""
    f = np.arange(120.0, 1000.0 + 1e-9, 0.5)
    h = synth.transmissibility(modes, f).values
    rng = np.random.default_rng(rng_seed(4))
    h = h + 0.01 * np.abs(h).mean() * (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape))
    fast = lscf.poles_all_orders(h, f, 120, step=2)
    monkeypatch.setattr(polyroots, "roots_sequence",
                        lambda coefficients: [polyroots.companion_roots(np.asarray(a)) for a in coefficients])
    reference = lscf.poles_all_orders(h, f, 120, step=2)
    assert [o["order"] for o in fast] == [o["order"] for o in reference]
    for a, b in zip(fast, reference):
        assert a["poles"].size == b["poles"].size
        assert _paired_error(a["poles"], b["poles"]) < 1e-9
