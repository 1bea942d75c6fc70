"""hcdamp.data.correlation: MAC, AutoMAC, COMAC and pairing, on known answers.

Convention under test: shapes are (dof, mode) — columns are modes.
"""

import numpy as np
import pytest

from hcdamp.data import correlation as corr
from hcdamp.data.errors import InputError


def _orthonormal(rng, n_dof, n_mode, complex_=False):
    a = rng.standard_normal((n_dof, n_mode))
    if complex_:
        a = a + 1j * rng.standard_normal((n_dof, n_mode))
    q, _ = np.linalg.qr(a)
    return q


def test_mac_of_identical_shapes_is_one_and_of_orthogonal_shapes_zero(rng_seed):
    rng = np.random.default_rng(rng_seed(11))
    phi = _orthonormal(rng, 12, 4)
    m = corr.mac(phi, phi)
    np.testing.assert_allclose(m, np.eye(4), atol=1e-12)  # orthonormal columns: identity
    np.testing.assert_allclose(np.diag(corr.automac(phi)), 1.0, rtol=1e-12)


def test_mac_is_scale_sign_and_phase_invariant(rng_seed):
    rng = np.random.default_rng(rng_seed(12))
    a = rng.standard_normal((10, 3)) + 1j * rng.standard_normal((10, 3))
    b = rng.standard_normal((10, 3))
    scaled = a * np.array([-3.0, 0.2j, 5 * np.exp(0.7j)])
    np.testing.assert_allclose(corr.mac(scaled, b), corr.mac(a, b), rtol=1e-12)
    np.testing.assert_allclose(corr.mac_columns(a, scaled), 1.0, rtol=1e-12)


def test_mac_known_value_and_complex_shapes():
    # columns (1, 0) and (1, 1): |1|^2 / (1 * 2) = 0.5
    a = np.array([[1.0, 1.0], [0.0, 1.0]])
    np.testing.assert_allclose(corr.mac(a, a), [[1.0, 0.5], [0.5, 1.0]], rtol=1e-15)
    # complex: (1, i) against (1, 1): |1 - i|^2 / (2 * 2) = 0.5; against (1, i) conjugated: 0
    c = np.array([[1.0], [1j]])
    np.testing.assert_allclose(corr.mac(c, np.array([[1.0], [1.0]])), [[0.5]], rtol=1e-15)
    np.testing.assert_allclose(corr.mac(c, c.conj()), [[0.0]], atol=1e-15)


def test_mass_weighted_mac_of_m_orthogonal_modes_is_identity(rng_seed):
    rng = np.random.default_rng(rng_seed(13))
    n = 8
    M = np.diag(rng.uniform(0.5, 2.0, n))
    K = rng.standard_normal((n, n))
    K = K @ K.T + n * np.eye(n)
    import scipy.linalg

    _, phi = scipy.linalg.eigh(K, M)
    np.testing.assert_allclose(corr.mac(phi, phi, weight=M), np.eye(n), atol=1e-10)
    assert np.max(np.abs(corr.mac(phi, phi) - np.eye(n))) > 1e-3  # unweighted: not orthogonal


def test_pairing_recovers_a_permutation(rng_seed):
    rng = np.random.default_rng(rng_seed(14))
    a = rng.standard_normal((13, 5))
    perm = [3, 0, 4, 1, 2]
    b = a[:, perm] * np.array([2.0, -1.0, 0.5j, 3.0, -0.1])
    pairs = corr.pair(corr.mac(a, b))
    assert pairs.tolist() == [[i, perm.index(i)] for i in range(5)]
    # with a frequency window: the pair outside the window is dropped, the others stay
    f_a = np.array([100.0, 200.0, 300.0, 400.0, 500.0])
    f_b = f_a[perm] * np.array([1.0, 1.0, 1.0, 1.0, 1.5])
    pairs = corr.pair(corr.mac(a, b), frequency=(f_a, f_b), window=0.2)
    assert [tuple(p) for p in pairs] == [(i, perm.index(i)) for i in range(5) if i != perm[4]]


def test_comac_known_values():
    # two paired modes over three DOFs; DOF 2 of b has the wrong sign in mode 2
    a = np.array([[1.0, 1.0], [2.0, -1.0], [1.0, 2.0]])
    b = a.copy()
    b[2, 1] = -2.0
    # b's scale factors onto a: mode 1: 1; mode 2: (1 + 1 - 4)/6 = -1/3
    # DOF 2: a = (1, 2), b~ = (1, 2/3): |1 + 4/3|^2 / (5 * (1 + 4/9)) = (49/9) / (65/9) = 49/65
    c = corr.comac(a, b, pairs=[[0, 0], [1, 1]])
    # DOF 0: a = (1, 1), b~ = (1, -1/3): |1 - 1/3|^2 / (2 * 10/9) = (4/9) / (20/9) = 0.2
    # DOF 1: a = (2, -1), b~ = (2, 1/3): |4 - 1/3|^2 / (5 * 37/9) = (121/9) / (185/9) = 121/185
    np.testing.assert_allclose(c, [0.2, 121 / 185, 49 / 65], rtol=1e-12)
    np.testing.assert_allclose(corr.comac(a, a * np.array([-4.0, 0.3j])), 1.0, rtol=1e-12)


def test_comac_flags_the_bad_sensor(rng_seed):
    rng = np.random.default_rng(rng_seed(15))
    a = rng.standard_normal((20, 4))
    b = a[:, [1, 0, 3, 2]] * np.array([1.5, -2.0, 0.5, 1j])
    b[7] = rng.standard_normal(4)
    c = corr.comac(a, b)
    assert np.argmin(c) == 7 and np.delete(c, 7).min() > 0.9 > c[7]


def test_bad_input_is_an_input_error():
    with pytest.raises(InputError, match="same DOFs"):
        corr.mac(np.ones((3, 2)), np.ones((4, 2)))
    with pytest.raises(InputError, match="NaN"):
        corr.mac(np.array([[1.0], [np.nan]]), np.ones((2, 1)))
    with pytest.raises(InputError, match="at least one pair"):
        corr.comac(np.eye(3), np.eye(3), pairs=np.empty((0, 2)))


def test_expansion_and_ema_names_are_adaptors_of_the_one_implementation(rng_seed):
    """expansion.correlate (mode, dof) and ema.mac (dof, mode) give the same numbers, transposed."""
    from hcdamp.ema import mac as emac
    from hcdamp.expansion.correlate import mac as xmac
    from hcdamp.expansion.correlate import pair_modes

    rng = np.random.default_rng(rng_seed(16))
    a, b = rng.standard_normal((9, 3)), rng.standard_normal((9, 4))
    np.testing.assert_array_equal(xmac(a.T, b.T), emac.mac(a, b))
    np.testing.assert_array_equal(emac.mac(a, b), corr.mac(a, b))
    m = corr.mac(a, b)
    f_a, f_b = np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.0, 4.0])
    p = corr.pair(m, min_mac=0.0, frequency=(f_a, f_b), window=10.0)
    assert pair_modes(m, f_a, f_b, window=10.0, min_mac=0.0).tolist() == p[:, 1].tolist()
    assert emac.pair(m, 0.0).tolist() == corr.pair(m, 0.0).tolist()
