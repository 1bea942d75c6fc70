"""Two-harmonic balance of the modal plate with describing-function cells (L1, ``harmonics = 2``).

The single-harmonic balance (:mod:`hcdamp.dem.coupling.harmonic`) drops the second harmonic of
the cells' wall force.  Here it drives the plate at ``2 w`` and the walls' second
harmonic feeds back on the cells through the two-harmonic maps
(:mod:`hcdamp.dem.coupling.second_harmonic`).  With the point accelerations ``a1`` (at ``w``)
and ``a2`` (at ``2 w``), the cells' forces ``F1 = -m d1 a1`` and ``F2 = -m nu a1^2/|a1|``
(``m``: the particle mass a point carries) and the plate's point receptances ``G(w) =
w^2 Phi_P H(w)^-1 Phi_P^T``, the balance is::

    a1 = a0 + G(w) (m d1 a1),       a2 = G(2 w) (m nu a1^2 / |a1|),

with ``d1 = d1_map(|a1|, f) + [d1(|a1|, f, z) - d1(|a1|, f, 0)]`` and ``nu(|a1|, f, z)``,
``z = a2 |a1| / a1^2``.  It is solved at each frequency by a damped Newton method on
the ``4 P`` real unknowns (finite-difference Jacobian: the maps are piecewise linear),
vectorised over frequencies and started from the single-harmonic solution with the
second harmonic it implies (the one-way estimate ``a2 = G(2w) (m nu(z=0) a1^2/|a1|)``).
The base moves at ``w`` only.

Measured against L2 (BENCHMARKS.md, session 5): this is what closes the single-harmonic
L1's over-damping of (3,1) at 75% fill, whose low flank drives (3,3) at ``2 f``.
"""

import time
import warnings

import numpy as np

from hcdamp.dem.coupling.receptance import linear_points, plate_receptance, plate_response
from hcdamp.data.constants import G


class _System:
    """Residual of the two-harmonic balance at a set of frequencies (rows)."""

    def __init__(self, G1, G2, a0, mass, freq, functions, functions_2h, group):
        self.G1, self.G2, self.a0, self.mass, self.freq = G1, G2, a0, mass, freq
        self.functions, self.functions_2h, self.group = functions, functions_2h, group

    def forces(self, a1, a2, rows):
        """``(m d1, m nu a1^2/|a1|, z)`` at accelerations (m/s^2) of `rows`."""
        mag = np.abs(a1)
        u = mag / G
        unit = np.where(mag == 0, 1.0, a1 / np.where(mag == 0, 1.0, mag))  # e^{i arg a1}
        z = a2 / np.where(mag == 0, 1.0, mag) / unit**2
        d1 = np.empty(a1.shape, complex)
        nu = np.empty(a1.shape, complex)
        f = np.broadcast_to(self.freq[rows][:, None], a1.shape)
        for g, (fn, fn2) in enumerate(zip(self.functions, self.functions_2h)):
            cols = np.flatnonzero(self.group == g)
            base, _ = fn.dynamic_mass_ratio(u[:, cols], f[:, cols])
            change, nu[:, cols] = fn2(u[:, cols], f[:, cols], z[:, cols])
            d1[:, cols] = base + change
        m = self.mass[None, :]
        return m * d1, m * nu * mag * unit**2, z

    def loads(self, x, rows):
        """Point loads ``(m d1 a1, m nu a1^2/|a1|)`` (N) of the unknowns `x` (rows, 4P) in g."""
        a1, a2 = _unpack(x, self.mass.size)
        D1, f2, _ = self.forces(a1, a2, rows)
        return D1 * a1, f2

    def residual(self, x, rows, loads=None):
        """Residual (rows, 4P) in g of the unknowns `x` (rows, 4P) in g."""
        a1, a2 = _unpack(x, self.mass.size)
        g1, g2 = self.loads(x, rows) if loads is None else loads
        r1 = a1 - self.a0[rows] - np.einsum("fij,fj->fi", self.G1[rows], g1)
        r2 = a2 - np.einsum("fij,fj->fi", self.G2[rows], g2)
        return _pack(r1, r2)

    def jacobian(self, x, rows, loads, h):
        """``d residual / d x`` (rows, 4P, 4P) by finite differences of the loads.

        A point's loads depend on its own four unknowns only, so four evaluations (one
        component of every point at once) give all ``4 x 4`` point blocks.
        """
        P = self.mass.size
        dg = np.empty((2, rows.size, 4, P), complex)  # d(load) / d(component k of the same point)
        for k in range(4):
            xp = x.copy()
            xp[:, k * P:(k + 1) * P] += h
            g1, g2 = self.loads(xp, rows)
            dg[0, :, k], dg[1, :, k] = (g1 - loads[0]) / h, (g2 - loads[1]) / h
        eye = np.eye(P)
        C = np.zeros((2, rows.size, P, 4, P), complex)  # (harmonic, row, residual point, k, point)
        C[0, :, :, 0], C[0, :, :, 1], C[1, :, :, 2], C[1, :, :, 3] = eye, 1j * eye, eye, 1j * eye
        for n, Gn in enumerate((self.G1, self.G2)):
            C[n] -= Gn[rows][:, :, None, :] * dg[n][:, None, :, :] / G
        C = C.reshape(2, rows.size, P, 4 * P)
        return np.concatenate([C[0].real, C[0].imag, C[1].real, C[1].imag], axis=1)


def _pack(a1, a2):
    return np.concatenate([a1.real, a1.imag, a2.real, a2.imag], axis=1) / G


def _unpack(x, P):
    return (x[:, :P] + 1j * x[:, P:2 * P]) * G, (x[:, 2 * P:3 * P] + 1j * x[:, 3 * P:]) * G


def _newton(system, x0, tol, max_iter, h=1e-7):
    """Damped Newton with a finite-difference Jacobian, vectorised over rows."""
    nf, n = x0.shape
    x = x0.copy()
    rows = np.arange(nf)
    conv = np.zeros(nf, bool)
    iters = np.full(nf, max_iter)
    loads = system.loads(x, rows)
    r = system.residual(x, rows, loads)
    for it in range(max_iter + 1):
        res = np.abs(r).max(axis=1) / np.maximum(np.abs(x[rows]).max(axis=1), 1e-12)
        done = res < tol
        conv[rows[done]] = True
        iters[rows[done]] = it
        if done.all() or it == max_iter:
            break
        keep = ~done
        rows, x_a, r_a = rows[keep], x[rows[keep]], r[keep]
        loads = tuple(g[keep] for g in loads)
        step_h = h * np.maximum(np.abs(x_a).max(axis=1, keepdims=True), 1e-3)
        J = system.jacobian(x_a, rows, loads, step_h)
        dx = -np.linalg.solve(J, r_a[:, :, None])[:, :, 0]
        lam = np.ones(rows.size)
        trial = x_a + dx
        loads = system.loads(trial, rows)
        rt = system.residual(trial, rows, loads)
        for _ in range(8):  # backtracking where the residual grew
            worse = np.flatnonzero(np.abs(rt).max(axis=1) >= np.abs(r_a).max(axis=1))
            if worse.size == 0:
                break
            lam[worse] /= 2
            trial[worse] = x_a[worse] + lam[worse, None] * dx[worse]
            sub = system.loads(trial[worse], rows[worse])
            for g, gs in zip(loads, sub):
                g[worse] = gs
            rt[worse] = system.residual(trial[worse], rows[worse], sub)
        x[rows] = trial
        r = rt
    return x, conv, iters


def refine(solution, modes, phi_points, phi_sensors, maps, maps_2h, bound="mean", tol=1e-7, max_iter=40,
           modes_up_to_hz=None):
    """Two-harmonic balance, started from a single-harmonic solution.

    Parameters
    ----------
    solution : xarray.Dataset
        :func:`hcdamp.dem.coupling.harmonic.harmonic_balance` output (its frequencies, points
        and base amplitude are used).
    modes, phi_points, phi_sensors :
        As for :func:`hcdamp.dem.coupling.harmonic.harmonic_balance`; `modes` must reach twice
        the top frequency.
    maps : sequence of xarray.Dataset
        The single-harmonic maps, one per patch.
    maps_2h : sequence of xarray.Dataset
        The two-harmonic maps (:mod:`hcdamp.dem.coupling.second_harmonic`), one per patch.
    bound : {"mean", "lo", "hi"}
        Single-harmonic map estimate.
    tol : float
        Convergence tolerance on the max-norm residual relative to the largest unknown.
    max_iter : int
        Newton iterations.
    modes_up_to_hz : float, optional
        Frequency up to which `modes` holds every plate mode (the scene's
        ``max_mode_hz``; default: the highest retained mode).

    Returns
    -------
    xarray.Dataset
        `solution` with ``frf``, ``cell_accel``, ``dynamic_mass`` (the first harmonic's,
        with the second harmonic's correction), ``modal``, ``converged`` and ``iterations``
        replaced, plus ``frf_2h(frequency, response, reference)`` (the responses' second
        harmonic per unit base acceleration, g/g), ``cell_accel_2h`` (g) and the complex
        ``cell_z`` (``a2 |a1| / a1^2``) over ``(frequency, point)``; attrs
        ``harmonics = 2`` and ``cpu_2h_s``.

    Warns
    -----
    RuntimeWarning
        Where Newton's method does not converge, or ``|a2| / |a1|`` leaves the map.
    """
    from hcdamp.dem.coupling.second_harmonic import SecondHarmonicFunction
    from hcdamp.dem.coupling.surrogate import DescribingFunction

    t0 = time.process_time()
    f = solution["frequency"].values
    w = 2 * np.pi * f
    reach = modes["frequency"].values.max() if modes_up_to_hz is None else modes_up_to_hz
    if 2 * f.max() > reach:
        warnings.warn(f"modes are retained up to {reach:.0f} Hz, below twice the top "
                      f"frequency {f.max():g} Hz: the second harmonic misses modes", RuntimeWarning, stacklevel=2)
    phi_p = np.asarray(phi_points, float)
    phi_s = np.asarray(phi_sensors, float)
    Ab = solution.attrs["base_accel_g"] * G
    mass = solution["particle_mass_kg"].values
    group = solution["patch"].values
    functions = [DescribingFunction(m, bound=bound) for m in maps]
    functions_2h = [SecondHarmonicFunction(m) for m in maps_2h]
    H1, G1, a0 = plate_receptance(modes, phi_p, w, Ab)
    H2, G2, _ = plate_receptance(modes, phi_p, 2 * w)
    system = _System(G1, G2, a0, mass, f, functions, functions_2h, group)
    rows = np.arange(f.size)
    a1 = linear_points(G1, solution["dynamic_mass"].values, a0)
    _, f2, _ = system.forces(a1, np.zeros_like(a1), rows)
    a2 = np.einsum("fij,fj->fi", G2, f2)
    x, conv, iters = _newton(system, _pack(a1, a2), tol, max_iter)
    for side in (-1, 1):  # continuation: restart failures from the nearest converged neighbour
        bad, good = np.flatnonzero(~conv), np.flatnonzero(conv)
        if bad.size == 0 or good.size == 0:
            break
        nb = good[np.clip(np.searchsorted(good, bad) + min(side, 0), 0, good.size - 1)]
        sub = _System(G1[bad], G2[bad], a0[bad], mass, f[bad], functions, functions_2h, group)
        xb, cb, ib = _newton(sub, x[nb], tol, max_iter)
        x[bad[cb]], conv[bad[cb]], iters[bad] = xb[cb], True, iters[bad] + ib
    a1, a2 = _unpack(x, mass.size)
    D1, f2, z = system.forces(a1, a2, rows)
    if not conv.all():
        bad = f[~conv]
        warnings.warn(f"two-harmonic balance did not converge at {bad.size} of {f.size} frequencies "
                      f"({bad.min():g}-{bad.max():g} Hz): see 'converged'", RuntimeWarning, stacklevel=2)
    zmax = min(fn.max_ratio for fn in functions_2h)
    # beyond the map's |z| it matters only where the walls could lift the bed, |a1| (1 + |z|) > 1 g
    # (a bed at rest moves with its walls); nodal points with |a1| ~ 0 reach any |z| harmlessly
    zf = np.where(np.abs(a1) * (1.0 + np.abs(z)) > G, np.abs(z), 0.0)
    if zf.max(initial=0.0) > zmax:
        warnings.warn(f"the walls' second harmonic reaches {zf.max():.2f} of the first where the bed can fly, "
                      f"beyond the two-harmonic map's {zmax:g}: held at its edge", RuntimeWarning, stacklevel=2)
    Q1, a1_s = plate_response(modes, H1, w, Ab, D1 * a1, phi_p, phi_s)
    _, a2_s = plate_response(modes, H2, 2 * w, 0.0, f2, phi_p, phi_s)
    out = solution.copy()
    out["frf"] = (out["frf"].dims, (a1_s / Ab)[:, :, None], out["frf"].attrs)
    out["frf_2h"] = (out["frf"].dims, (a2_s / Ab)[:, :, None],
                     {"units": "g/g", "long_name": "second harmonic of the response per unit base acceleration"})
    out["cell_accel"] = (("frequency", "point"), np.abs(a1) / G, out["cell_accel"].attrs)
    out["cell_accel_2h"] = (("frequency", "point"), np.abs(a2) / G, {"units": "g"})
    out["cell_z"] = (("frequency", "point"), z, {"units": "1", "long_name": "a2 |a1| / a1^2 at the point"})
    out["dynamic_mass"] = (("frequency", "point"), D1, out["dynamic_mass"].attrs)
    out["modal"] = (("frequency", "mode"), Q1 / Ab, out["modal"].attrs)
    out["converged"] = ("frequency", conv & solution["converged"].values)
    out["iterations"] = ("frequency", iters)
    out.attrs.update(harmonics=2, cpu_2h_s=time.process_time() - t0,
                     assumptions=out.attrs["assumptions"].replace("single harmonic", "two harmonics"))
    return out
