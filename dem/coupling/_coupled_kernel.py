"""Numba kernel of the coupled transient: modal plate and DEM cells in one time loop.

One step ``n -> n+1`` (staggered, explicit, dt fixed):

1. base: ``v_b += a dt``, ``z_b += v_b dt + a dt^2/2`` with ``a`` the base acceleration
   at mid-step;
2. plate: every mode advances exactly under the modal force ``g_n = -Gamma a +
   sum_c s_c (row_w F_z + row_dwdy M_x - row_dwdx M_y)`` held over the step
   (zero-order hold), ``s_c`` the cells each representative stands for;
3. walls of cell ``c``: absolute deflection ``Phi_c q_{n+1} + z_b`` and slopes at the end
   of the step, rates at mid-step (``(x_{n+1} - x_n) / dt``), the DEM kernel's contract;
4. DEM: :func:`dem.particles.kernels.step_cell` for every cell (velocity Verlet), which
   writes the wall reactions at ``n+1`` used by the next step.

At every ``sps``-th step (the output samples) the modal velocities and the base
velocity are stored; the recording is their difference quotient (a boxcar average of
the acceleration over each sample interval, identical on every channel, so it cancels
in the transmissibility and keeps impact spikes from aliasing).

The loop is serial: every step couples all cells through the plate, and a parallel
region per step (~1 us of simulated time, ~100 us of work for 100 cells) costs more in
thread wake-ups than it gains on a shared 2-core machine.  Run independent scenes in
parallel instead (``hcdamp sweep``).
"""

from numba import njit

from dem.particles.kernels import step_cell


@njit(cache=True, nogil=True)
def coupled_chunk(n_steps, step0, sps, A, B, gamma, rows, scale, accel_mid, q, qd, base,
                  ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction, out_qd, out_vb):
    """Advance plate and cells `n_steps` steps from global step `step0`.

    Parameters
    ----------
    n_steps, step0, sps : int
        Steps to take, global index of the first, steps per output sample.
    A, B : numpy.ndarray
        ``(nm, 2, 2)``, ``(nm, 2)`` exact modal propagators (:func:`dem.coupling.modal.propagator`).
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
    ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction
        DEM state (:mod:`dem.particles.kernels` layout), updated in place.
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
    g = q.copy()
    qn = q.copy()
    k_out = 0
    for s in range(n_steps):
        if (step0 + s) % sps == 0:
            for k in range(nm):
                out_qd[k_out, k] = qd[k]
            out_vb[k_out] = base[1]
            k_out += 1
        a = accel_mid[s]
        for k in range(nm):
            g[k] = -gamma[k] * a
        for c in range(nc):
            fz = scale[c] * reaction[c, 0]
            mx = scale[c] * reaction[c, 1]
            my = scale[c] * reaction[c, 2]
            for k in range(nm):
                g[k] += rows[c, 0, k] * fz + rows[c, 2, k] * mx - rows[c, 1, k] * my
        for k in range(nm):
            qn[k] = q[k]
            x0 = q[k]
            v0 = qd[k]
            q[k] = A[k, 0, 0] * x0 + A[k, 0, 1] * v0 + B[k, 0] * g[k]
            qd[k] = A[k, 1, 0] * x0 + A[k, 1, 1] * v0 + B[k, 1] * g[k]
        z0 = base[0]
        base[0] = z0 + base[1] * dt + 0.5 * a * dt * dt
        base[1] = base[1] + a * dt
        vzb = (base[0] - z0) / dt
        for c in range(nc):
            w = base[0]
            sx = 0.0
            sy = 0.0
            wd = vzb
            sxd = 0.0
            syd = 0.0
            for k in range(nm):
                dq = (q[k] - qn[k]) / dt
                w += rows[c, 0, k] * q[k]
                sx += rows[c, 1, k] * q[k]
                sy += rows[c, 2, k] * q[k]
                wd += rows[c, 0, k] * dq
                sxd += rows[c, 1, k] * dq
                syd += rows[c, 2, k] * dq
            kin[c, 0] = w
            kin[c, 1] = sx
            kin[c, 2] = sy
            kin[c, 3] = wd
            kin[c, 4] = sxd
            kin[c, 5] = syd
        for c in range(nc):
            step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)
    return k_out
