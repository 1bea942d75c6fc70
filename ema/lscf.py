"""Poly-reference least-squares complex-frequency (LSCF, PolyMAX-style) poles for all orders at once.

Model (right matrix fraction, real coefficients, z-domain): for each output ``o``

    H_o(ω) ≈ B_o(z) A(z)⁻¹,   z = e^{i(ω − ω_lo)Δt},  Δt = 1/(2 (f_hi − f_lo)),
    A(z) = Σ_{j=0}^{p} A_j z^j  (n_i × n_i, A_p = I),   B_o(z) = Σ_j β_oj z^j  (1 × n_i).

The linearised equation error X β_o + Y_o α with X = [z^j], Y_o = −[z^j H_o] is
minimised over β_o and α.  The band is zoomed onto the upper half of the unit circle
(θ ∈ [0, π]; real coefficients mirror it onto [−π, 0]) so that the basis z^j stays
orthogonal to high order; a z-domain pole maps back to λ = ln(z)/Δt + iω_lo.  Eliminating β_o gives the reduced normal equations
M α = 0, M = Σ_o (T_o − S_oᵀ R⁻¹ S_o) (Guillaume et al. 2003; Peeters et al. 2004).

Speed: with uniform line weights R, S_o and T are (block) Toeplitz in the polynomial
powers, so they are built from lag sums s_o(m) = Σ_k H_ok z_k^m (one matrix product).
The matrices of order p are the leading blocks of those of the highest order, and the
Cholesky factor L of R is nested the same way, so with G_o = L⁻¹ S_o

    M_p = T_p − Σ_{k ≤ p} C_k,    C_k = Σ_o G_o[k]ᵀ G_o[k]   (rows k of G_o),

i.e. every order of the stabilization diagram costs one cumulative sum after a single
O(N_o p³) pass, instead of O(N_o p³) per order.  With one reference the denominator is a
scalar polynomial, whose roots are warm-started from the previous order's
(:func:`hcdamp.ema.polyroots.roots_sequence`, O(p²) per order instead of the companion's O(p³)).
"""

import numpy as np
from scipy.linalg import solve_triangular
from threadpoolctl import threadpool_limits

from hcdamp.data.errors import InputError
from hcdamp.ema import polyroots

#: Outputs (the strongest) on which pole shapes are evaluated for the MAC stability criterion.
SHAPE_OUTPUTS = 32


def _lag_matrix(theta, max_lag):
    """e^{i m θ_k} for m = -max_lag..max_lag, shape (F, 2*max_lag+1)."""
    m = np.arange(-max_lag, max_lag + 1)
    return np.exp(1j * np.outer(theta, m))


def _toeplitz_index(p1, n_i):
    """Lag index (l − j + p) for block rows (j, i) and block columns (l, i'), order-major."""
    j = np.repeat(np.arange(p1), n_i)
    return j[None, :] - j[:, None]


@threadpool_limits.wrap(limits=1, user_api="blas")  # threaded BLAS only loses on these small solves
def poles_all_orders(values, frequency, max_order, min_order=2, step=1, weights=None):
    """LSCF poles and pole shape vectors for every denominator order up to `max_order`.

    Parameters
    ----------
    values : array_like, shape (F, n_outputs, n_inputs)
        FRF lines in the band, complex.
    frequency : array_like, shape (F,)
        Frequency lines (Hz), increasing.
    max_order : int
        Highest denominator order p (a single-reference order p has p poles, p/2 modes).
    min_order : int
        Lowest order returned.
    step : int
        Order increment (2 matches codes that count modes, one pole pair per step).
    weights : array_like, shape (n_outputs,), optional
        Per-output weights; default 1/RMS of each output (all channels count alike).

    Returns
    -------
    list of dict
        One per order: ``order``, ``poles`` (complex, rad/s, Im > 0, stable), ``shapes``
        (n_sub, n_poles) complex residue-shape vectors (arbitrary scale per pole) on the
        outputs ``outputs`` (the :data:`SHAPE_OUTPUTS` strongest, all if fewer).
    """
    h = np.asarray(values)
    if h.ndim != 3:
        raise InputError("LSCF needs FRF values shaped (frequency, response, reference)")
    f = np.asarray(frequency, dtype=float)
    n_f, n_o, n_i = h.shape
    if not (isinstance(max_order, (int, np.integer)) and max_order >= 1):
        raise InputError(f"max_order must be a positive integer, got {max_order!r}")
    if n_f * n_o <= (max_order + 1) * (n_o + n_i):
        raise InputError(f"{n_f} lines are too few for LSCF order {max_order}; widen the band or lower the order")
    if weights is None:
        weights = 1.0 / np.sqrt(np.mean(np.abs(h) ** 2, axis=(0, 2)))
    weights = np.asarray(weights, dtype=float)
    h = h * weights[None, :, None]
    dt = 1.0 / (2.0 * (f[-1] - f[0]))
    theta = 2 * np.pi * (f - f[0]) * dt
    p1 = max_order + 1
    lags = _lag_matrix(theta, max_order)  # (F, 2p+1)
    idx = _toeplitz_index(p1, 1) + max_order  # (p1, p1)
    # R = Re Σ_k z^{l-j}  (real-stacked Gram matrix of X), nested Cholesky
    r = lags.sum(axis=0).real[idx]
    try:
        chol = np.linalg.cholesky(r)
    except np.linalg.LinAlgError:
        raise InputError(f"LSCF order {max_order} is too high for {n_f} frequency lines") from None
    chol_inv_t = solve_triangular(chol, np.eye(p1), lower=True).T  # L^{-T}; its leading blocks are L_p^{-T}
    # S_o[(j), (l, i)] = -Re Σ_k H_oi z^{l-j}
    s_lag = (h.reshape(n_f, -1).T @ lags).reshape(n_o, n_i, -1)  # (o, i, lag)
    s = -s_lag.real[:, :, idx]  # (o, i, j, l)
    s = np.moveaxis(s, 1, -1).reshape(n_o, p1, p1 * n_i)  # columns (l, i) order-major
    # T[(j,i),(l,i')] = Re Σ_o Σ_k conj(H_oi) H_oi' z^{l-j}
    hh = np.einsum("koi,koq->kiq", h.conj(), h)  # (F, i, i')
    t_lag = (hh.reshape(n_f, -1).T @ lags).real.reshape(n_i, n_i, -1)  # (i, i', lag)
    t = t_lag[:, :, idx]  # (i, i', j, l)
    t = t.transpose(2, 0, 3, 1).reshape(p1 * n_i, p1 * n_i)
    # G_o = L^{-1} S_o; C_k = Σ_o G_o[k]^T G_o[k]; cumulative over k
    g = (chol_inv_t.T @ np.moveaxis(s, 0, 1).reshape(p1, n_o * p1 * n_i)).reshape(p1, n_o, p1 * n_i)
    c_cum = np.ascontiguousarray(g.transpose(0, 2, 1)) @ g
    np.cumsum(c_cum, axis=0, out=c_cum)
    # pole shapes only serve the MAC stability criterion: a subset of the strongest outputs suffices
    sub = np.sort(np.argsort(-np.sum(np.abs(h) ** 2, axis=(0, 2)))[:SHAPE_OUTPUTS])
    g_sub = np.ascontiguousarray(g[:, sub, :])

    def denominator(p):
        """α of order p (p n_i × n_i; A_p = I), or None when M_p is singular."""
        m = p * n_i
        mp = t[: m + n_i, : m + n_i] - c_cum[p, : m + n_i, : m + n_i]
        try:
            return np.linalg.solve(mp[:m, :m], -mp[:m, m:])
        except np.linalg.LinAlgError:
            return None

    def companion_eig(alpha):
        """Eigenvalues and vectors of the block companion matrix of A(z) (poly-reference)."""
        m = alpha.shape[0]
        p = m // n_i
        comp = np.zeros((m, m))
        comp[:-n_i, n_i:] = np.eye(m - n_i)
        comp[-n_i:, :] = -alpha.reshape(p, n_i, n_i).transpose(1, 0, 2).reshape(n_i, m)  # [-A_0 ... -A_{p-1}]
        return np.linalg.eig(comp)

    def poles_and_shapes(p, alpha, zr, vec):
        keep = (np.abs(zr) < 1) & (zr.imag > 0)
        zr, vec = zr[keep], vec[:n_i, keep]
        lam = np.log(zr) / dt + 2j * np.pi * f[0]
        # numerator β_o = -R_p^{-1} S_o,p α (normal equations), shapes B_o(z_r) v_r
        full = np.vstack([alpha, np.eye(n_i)])  # (m + n_i, n_i)
        ga = g_sub[: p + 1, :, : (p + 1) * n_i] @ full  # (p+1, o, n_i)
        beta = (-chol_inv_t[: p + 1, : p + 1] @ ga.reshape(p + 1, -1)).reshape(p + 1, sub.size, n_i)
        zpow = np.vander(zr, p + 1, increasing=True).T  # z_r^j, (p+1, poles)
        shapes = np.sum((beta.transpose(2, 1, 0) @ zpow) * vec[:, None, :], axis=0)  # Σ_i Σ_j β_oji z_r^j v_ir
        return {"order": p, "poles": lam, "shapes": shapes / weights[sub, None], "outputs": sub}

    orders = range(max(min_order, 1), max_order + 1, step)
    if n_i == 1:
        # scalar denominator: roots of every order warm-started from the previous one (ema.polyroots);
        # the eigenvector's single entry is 1
        solved = [(p, a) for p in orders if (a := denominator(p)) is not None]
        roots = polyroots.roots_sequence(a[:, 0] for _, a in solved)
        return [poles_and_shapes(p, a, z, np.ones((1, z.size))) for (p, a), z in zip(solved, roots)]

    # poly-reference: the block companion eigenproblem of each order (numpy's geev holds the GIL, so a
    # thread pool over the orders measured no gain: BENCHMARKS.md, modal)
    out = []
    for p in orders:
        alpha = denominator(p)
        if alpha is not None:
            out.append(poles_and_shapes(p, alpha, *companion_eig(alpha)))
    return out


def pole_frequency_damping(poles):
    """Return (undamped natural frequency in Hz, damping ratio) of continuous-time poles (rad/s)."""
    poles = np.asarray(poles)
    mag = np.abs(poles)
    return mag / (2 * np.pi), -poles.real / mag
