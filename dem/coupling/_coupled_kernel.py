"""Numba kernel of the coupled transient: modal plate and DEM cells in one time loop.

The loop runs in blocks of ``K`` steps (``K`` divides the steps per output sample; 8 by
default, 7.9 us).  Per block:

1. predictor: the plate (exact zero-order-hold modal steps) and the base
   (``v_b += a dt``, ``z_b += v_b dt + a dt^2/2``, ``a`` at mid-step) are advanced over
   the block under the base acceleration and the previous block's mean cell force,
   giving every cell's wall kinematics at each step: absolute deflection
   ``Phi_c q + z_b`` and slopes at the end of the step, rates at mid-step
   (``(x_{n+1} - x_n) / dt``) -- the DEM kernel's contract;
2. cells: each cell runs the ``K`` steps of :func:`hcdamp.dem.particles.kernels.step_cell`
   (velocity Verlet) back to back, its state hot in cache, and its wall reactions are
   averaged over the block;
3. corrector: the plate is advanced over the block again from the block's start under
   ``g = -Gamma a + sum_c s_c (row_w F_z + row_dwdy M_x - row_dwdx M_y)`` with the
   block-mean reactions, ``s_c`` the cells each representative stands for.  The
   momentum the cells exchange with the plate is exact; the walls' motion seen by the
   cells differs from the corrected one by the effect of the change of mean force
   between blocks over one block (``O(dF (K dt)^2 / m)``, nanometres).

At every ``sps``-th step (the output samples) the modal velocities and the base
velocity are stored; the recording is their difference quotient (a boxcar average of
the acceleration over each sample interval, identical on every channel, so it cancels
in the transmissibility and keeps impact spikes from aliasing).

The cells' step is compiled INTO this kernel (:data:`_step_cell`, numba IR inlining of
:func:`hcdamp.dem.particles.kernels.step_cell` and the kernels it calls), never called as a
shared symbol.  Numba names the callees in its cached object files with a counter of the
compiling session, so the copies of ``forces_cell`` linked into ``init_cells``,
``step_cells`` and a kernel calling them can carry the same symbol name, and a call
resolves to the copy the process loaded first; each copy is optimised in its own module
(fastmath) and differs in the last bits.  A run resumed in a fresh process (no settling
before the loop) ran another copy than the uninterrupted run and departed from it after
a few thousand steps of the chaotic bed (docs/notes/2026-12-19-checkpoint-resume.md).
Self-contained, the kernel computes the same bits whatever ran before it.

The loop is serial: every block couples all cells through the plate, and a parallel
region per block costs more in thread wake-ups than it gains on a shared 2-core
machine.  Run independent scenes in parallel instead (``hcdamp sweep``).
"""

import types

import numpy as np
from numba import njit

from hcdamp.dem.particles import kernels as _K


def _inlined(fn, env):
    """An ``inline="always"`` copy of the njit kernel `fn` whose globals are `env`.

    Numba's IR inlining (lowered with the caller's flags) is the only way to keep a
    callee out of the shared symbol table; the body is the kernel's own, not a copy of
    its source.
    """
    f = fn.py_func
    g = types.FunctionType(f.__code__, env, f.__name__, f.__defaults__, f.__closure__)
    g.__qualname__ = f"{f.__qualname__}_inlined"
    return njit(inline="always", nogil=True, fastmath=_K._FM)(g)


_ENV = dict(vars(_K))
_ENV["build_pair_list"] = _inlined(_K.build_pair_list, _ENV)
_ENV["forces_cell"] = _inlined(_K.forces_cell, _ENV)
#: :func:`hcdamp.dem.particles.kernels.step_cell`, inlined with its callees into :func:`coupled_chunk`.
_step_cell = _inlined(_K.step_cell, _ENV)


@njit(cache=True, nogil=True, inline="always")
def _advance(A, B, gamma, a, g_dem, q, qd, base, dt):
    """One exact modal step and one base step under base acceleration `a` and modal force `g_dem`."""
    for k in range(q.shape[0]):
        g = g_dem[k] - gamma[k] * a
        x0 = q[k]
        v0 = qd[k]
        q[k] = A[k, 0, 0] * x0 + A[k, 0, 1] * v0 + B[k, 0] * g
        qd[k] = A[k, 1, 0] * x0 + A[k, 1, 1] * v0 + B[k, 1] * g
    base[0] = base[0] + base[1] * dt + 0.5 * a * dt * dt
    base[1] = base[1] + a * dt


@njit(cache=True, nogil=True, fastmath=_K._FM)
def coupled_chunk(n_steps, step0, sps, block, A, B, gamma, rows, scale, accel_mid, q, qd, base, g_dem,
                  ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction, out_qd, out_vb):
    """Advance plate and cells `n_steps` steps (a multiple of `block`) from global step `step0`.

    Parameters
    ----------
    n_steps, step0, sps, block : int
        Steps to take, global index of the first, steps per output sample, steps per
        coupling block (divides `sps`).
    A, B : numpy.ndarray
        ``(nm, 2, 2)``, ``(nm, 2)`` exact modal propagators (:func:`hcdamp.dem.coupling.modal.propagator`).
    gamma : numpy.ndarray
        ``(nm,)`` participation, sqrt(kg).
    rows : numpy.ndarray
        ``(ncell, 3, nm)`` modal rows of w, dw/dx, dw/dy at the cells.
    scale : numpy.ndarray
        ``(ncell,)`` cells each representative stands for.
    accel_mid : numpy.ndarray
        ``(n_steps,)`` base acceleration at the mid-steps, m/s^2.
    q, qd : numpy.ndarray
        ``(nm,)`` modal displacement and velocity, updated in place.
    base : numpy.ndarray
        ``(2,)`` base displacement (m) and velocity (m/s), updated in place.
    g_dem : numpy.ndarray
        ``(nm,)`` modal force of the cells over the last block, updated in place.
    ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction
        DEM state (:mod:`hcdamp.dem.particles.kernels` layout), updated in place.
    dt : float
        Step, s.
    out_qd : numpy.ndarray
        ``(n_out, nm)`` modal velocities at the output steps of this chunk.
    out_vb : numpy.ndarray
        ``(n_out,)`` base velocity at the output steps.

    Returns
    -------
    int
        Output samples written.
    """
    nm = q.shape[0]
    nc = rows.shape[0]
    qp = q.copy()
    qdp = qd.copy()
    qprev = q.copy()
    bp = base.copy()
    kin_block = np.empty((block, nc, 6))
    mean = np.empty((nc, 3))
    k_out = 0
    for b0 in range(0, n_steps, block):
        # 1. predictor: wall kinematics over the block
        qp[:] = q
        qdp[:] = qd
        bp[:] = base
        for j in range(block):
            qprev[:] = qp
            z0 = bp[0]
            _advance(A, B, gamma, accel_mid[b0 + j], g_dem, qp, qdp, bp, dt)
            vzb = (bp[0] - z0) / dt
            for c in range(nc):
                w = bp[0]
                sx = 0.0
                sy = 0.0
                wd = vzb
                sxd = 0.0
                syd = 0.0
                for k in range(nm):
                    dq = (qp[k] - qprev[k]) / dt
                    w += rows[c, 0, k] * qp[k]
                    sx += rows[c, 1, k] * qp[k]
                    sy += rows[c, 2, k] * qp[k]
                    wd += rows[c, 0, k] * dq
                    sxd += rows[c, 1, k] * dq
                    syd += rows[c, 2, k] * dq
                kin_block[j, c, 0] = w
                kin_block[j, c, 1] = sx
                kin_block[j, c, 2] = sy
                kin_block[j, c, 3] = wd
                kin_block[j, c, 4] = sxd
                kin_block[j, c, 5] = syd
        # 2. cells, each through the whole block
        for c in range(nc):
            f0 = 0.0
            f1 = 0.0
            f2 = 0.0
            for j in range(block):
                for i in range(6):
                    kin[c, i] = kin_block[j, c, i]
                _step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)
                f0 += reaction[c, 0]
                f1 += reaction[c, 1]
                f2 += reaction[c, 2]
            mean[c, 0] = scale[c] * f0 / block
            mean[c, 1] = scale[c] * f1 / block
            mean[c, 2] = scale[c] * f2 / block
        for k in range(nm):
            g_dem[k] = 0.0
        for c in range(nc):
            for k in range(nm):
                g_dem[k] += rows[c, 0, k] * mean[c, 0] + rows[c, 2, k] * mean[c, 1] - rows[c, 1, k] * mean[c, 2]
        # 3. corrector: the plate over the block with the block's mean cell force
        for j in range(block):
            if (step0 + b0 + j) % sps == 0:
                for k in range(nm):
                    out_qd[k_out, k] = qd[k]
                out_vb[k_out] = base[1]
                k_out += 1
            _advance(A, B, gamma, accel_mid[b0 + j], g_dem, q, qd, base, dt)
    return k_out
