"""Roots of a sequence of real monic polynomials of growing degree, each started from the previous one's roots.

A single-reference LSCF stabilization diagram needs the roots of the denominator at every order
1 … p.  The usual way, the eigenvalues of the companion matrix (``numpy.roots``), is a dense QR
iteration: O(n³) per order, ~70% of the whole diagram's cost at order 240, and it holds the GIL.
No maintained Python package offers a warm-started polynomial root finder (PyPI has one
research-grade Aberth code for analytic functions), so it is written here.

The Ehrlich–Aberth simultaneous iteration (Bini 1996, the method of MPSolve) costs O(n²) per
sweep. Started from the previous order's roots plus the new degree's extra guesses, it converges
in 4–12 sweeps on LSCF denominators, and gives the companion eigenvalues to ~1e-13 relative.
Each root stops when its Newton correction reaches rounding level, or when |p(z)| is within the
rounding-error bound of Horner's rule. An order that has not converged after ``max_sweeps``, that
produced a non-finite root, or whose roots fail Vieta's sum and product checks (two approximations
on one root), falls back to the companion eigenvalues, so a hard polynomial
costs time but never a wrong root.
"""

import numba as nb
import numpy as np

EPS = np.finfo(float).eps


@nb.njit(cache=True)
def _newton_ratio(a, z):
    """Newton ratio p(z)/p'(z) of p(z) = z^n + Σ_k a_k z^k, and whether |p(z)| is at rounding level.

    Horner's rule in z inside the unit disc, in 1/z on the reversed polynomial outside it
    (so z^n never overflows)."""
    n = a.size
    if abs(z) <= 1.0:
        p, dp, bound, az = 1.0 + 0j, 0j, 1.0, abs(z)
        for k in range(n - 1, -1, -1):
            dp = dp * z + p
            p = p * z + a[k]
            bound = bound * az + abs(a[k])
        small = abs(p) <= 4 * EPS * bound
        return (p / dp if dp != 0 else 0j), small
    # p(z) = z^n q(y), y = 1/z, q(y) = 1 + a_{n-1} y + … + a_0 y^n:  p/p' = q / (y (n q − y q'))
    y = 1.0 / z
    ay = abs(y)
    q, dq, bound = a[0] + 0j, 0j, abs(a[0])
    for k in range(1, n):
        dq = dq * y + q
        q = q * y + a[k]
        bound = bound * ay + abs(a[k])
    dq = dq * y + q
    q = q * y + 1.0
    bound = bound * ay + 1.0
    den = y * (n * q - y * dq)
    return (q / den if den != 0 else 0j), abs(q) <= 4 * EPS * bound


@nb.njit(cache=True, nogil=True)
def _aberth(a, z, max_sweeps):
    """Refine the guesses ``z`` in place (Gauss–Seidel Aberth sweeps); return the sweeps used or -1."""
    n = a.size
    done = np.zeros(n, np.bool_)
    for sweep in range(max_sweeps):
        if done.all():
            return sweep
        for i in range(n):
            if done[i]:
                continue
            ratio, small = _newton_ratio(a, z[i])
            repulsion = 0j
            for j in range(n):
                d = z[i] - z[j]
                if j != i and d != 0:
                    repulsion += 1.0 / d
            step = ratio / (1.0 - ratio * repulsion)
            z[i] -= step
            done[i] = small or abs(step) <= 4 * EPS * abs(z[i])
    return max_sweeps if done.all() else -1


def companion_roots(a):
    """Roots of z^n + Σ_k a_k z^k as companion-matrix eigenvalues (the O(n³) reference and fallback)."""
    n = a.size
    comp = np.zeros((n, n))
    comp[:-1, 1:] = np.eye(n - 1)
    comp[-1, :] = -a
    return np.linalg.eigvals(comp)


def _extra_guesses(a, taken, count):
    """``count`` new starting points on the circle of the roots' geometric-mean radius, spread by the golden
    angle and kept off the guesses already ``taken`` (two equal guesses would converge to one root)."""
    radius = max(abs(a[0]), EPS) ** (1.0 / a.size)
    guesses, angle = [], 0.4
    while len(guesses) < count:
        z = radius * np.exp(1j * angle)
        angle += 2.39996  # the golden angle (rad)
        if all(abs(z - w) > 1e-3 * radius for w in (*taken, *guesses)):
            guesses.append(z)
    return np.array(guesses, dtype=complex)


def _consistent(a, z):
    """Vieta's checks Σ z = −a_{n−1} and |Π z| = |a_0|: two approximations that converged to one root
    (and left another unfound) fail them."""
    scale = np.sum(np.abs(z)) + abs(a[-1])
    if abs(np.sum(z) + a[-1]) > 1e-8 * scale:
        return False
    return a[0] == 0 or abs(np.sum(np.log(np.abs(z))) - np.log(abs(a[0]))) < 1e-8 * a.size


def roots_sequence(coefficients, max_sweeps=60):
    """Roots of each polynomial of a sequence, each warm-started from the one before.

    Parameters
    ----------
    coefficients : iterable of array_like, each shape (n,)
        Real coefficients a_0 … a_{n−1} (lowest power first) of the monic polynomials
        z^n + Σ_k a_k z^k. The degrees are best increasing in small steps (LSCF orders).
    max_sweeps : int
        Aberth sweeps allowed per polynomial before falling back to the companion eigenvalues.

    Returns
    -------
    list of ndarray
        The n complex roots of each polynomial (no particular order); real roots have a zero
        imaginary part.
    """
    out, previous = [], np.empty(0, complex)
    for a in coefficients:
        a = np.ascontiguousarray(a, dtype=float)
        if a.size == 0:
            out.append(np.empty(0, complex))
            continue
        if previous.size < a.size:
            z = np.concatenate([previous, _extra_guesses(a, previous, a.size - previous.size)])
        else:
            z = previous[np.argsort(-np.abs(previous))[: a.size]].copy()
        if _aberth(a, z, max_sweeps) < 0 or not np.all(np.isfinite(z)) or not _consistent(a, z):
            z = companion_roots(a)
        z.imag[np.abs(z.imag) <= 64 * EPS * np.abs(z)] = 0.0  # a real polynomial's real roots, as numpy gives them
        out.append(z)
        previous = z
    return out
