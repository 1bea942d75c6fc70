"""Numba kernels of the cell DEM: spheres in rigid hexagonal cells, velocity Verlet.

Every function here takes only numpy arrays and scalars, so it can be called from
another ``@njit`` function (the coupled plate-DEM transient does that).  The Python
API is :mod:`hcdamp.dem.particles.engine`; this module holds no Python objects.

Frames and conventions
----------------------
Particle positions are inertial, in metres, with the origin at the rest position of
the cell centre (mid-height of the core), Z up, gravity along -Z.  The cell moves
rigidly with the plate at its centre: deflection ``w`` (m) along Z and the small
rotation theta = (dw/dy, -dw/dx, 0) (right-handed, so ROTX = +dw/dy and
ROTY = -dw/dx as in :mod:`hcdamp.data.femodel`).  A cell-frame point p moves to
(0, 0, w) + p + theta x p; wall velocity at a point q (relative to the centre) is
(0, 0, dw/dt) + dtheta/dt x q.  Wall inward unit normals are the normalised
n0 + theta x n0 (the paper's eqs 7-10 with eq 10's sign and eq 7's tilt corrected):
the two face sheets at distance ``HZ`` from the centre, six hexagon walls at the
inscribed radius ``HHEX``.  Wall index: 0 bottom face, 1 top face, then (2k, 2k+1)
for the hexagon wall pairs with in-plane inward normals +/-(0, 1), +/-(cos30, sin30),
+/-(cos30, -sin30).

Contact law (docs/theory.md, "Particles in cells"): F_n = k_n d^(3/2) + c_n d^(1/4) dd/dt
with c_n = alpha sqrt(m* k_n), not clamped; tangential either regularised Coulomb
(``model`` 0) or a Mindlin/Cundall-Strack spring k_t = KT sqrt(d) capped at mu |F_n|,
with tangential damping CT d^(1/4) while sticking (LIGGGHTS' ``tangential history``,
``model`` 1).
Torques use the lever arms of eq 6: r - d/2 (pairs) and r - d (walls).

State layout (structure of arrays; float64 unless said; ``ncell`` cells of up to
``npmax`` particles)
-------------------------------------------------------------------------
``ps``      (ncell, NF, npmax)  per-particle fields X..RZ, WMASK (see the constants):
            position (m), velocity (m/s), angular velocity (rad/s), force (N) and
            torque (N m) of the last force evaluation, position at the last
            neighbour-list build (m), bit mask of walls in contact (as a float).
``hist_pp`` (ncell, npmax*(npmax-1)//2, 4)  pair tangential history xi (m) and an
            in-contact flag; pair (i < j) has row i*npmax - i*(i+1)//2 + j - i - 1.
``hist_pw`` (ncell, npmax*8, 4)  particle-wall history, row 8*i + wall.
``nl``      int32 (ncell, npmax*(npmax-1)//2, 3)  neighbour list: i, j, history row.
``ip``      int64 (ncell, NIP)  NP particles, NPAIR list length, MODEL (0 Coulomb,
            1 Mindlin), NBUILD list builds so far.
``cp``      (ncell, NCP)  cell parameters RAD..VREG (see the constants; SI units).
``en``      (ncell, NE)  accumulators: E_WALL work done by the walls on the
            particles (J), E_DAMP_PP / E_DAMP_PW normal-damping dissipation (J),
            E_TAN_PP / E_TAN_PW energy absorbed by tangential forces (J; friction
            dissipation plus the change of the stored tangential spring energy),
            E_MAXOVERLAP the largest overlap seen (m).
``kin``     (ncell, 6)  wall kinematics w, dw/dx, dw/dy (at the end of the step) and
            dw/dt, d(dw/dx)/dt, d(dw/dy)/dt (at the mid-step, like the particles'
            velocities in the force evaluation).  Accelerations are not needed: the
            particles move in the inertial frame.
``reaction`` (ncell, 3)  output: Fz (N) exerted by the particles on the cell walls
            (contact forces only; a resting bed gives minus its weight), Mx, My (N m)
            about the cell centre (right-handed, conjugate to ROTX and ROTY).  The next
            step reads it back (the wall work averages the loads of both ends of a step),
            so callers read it but never overwrite it between steps.

The step (coupling contract)
----------------------------
``step_cells(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)`` advances
every cell by ``dt`` (s) in parallel over cells (``prange``); ``step_cell(c, ...same...)``
does one cell (serial, for callers with their own loop or their own ``prange``).
Both are ``@njit(cache=True, nogil=True)`` and callable from other njit code.  Before
the first step call ``init_cells(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction)``
once (neighbour lists and initial forces).  A step is velocity Verlet: half kick with
the stored forces, drift, neighbour-list rebuild when a sphere moved more than half the
skin, force evaluation with walls at ``kin``, half kick.  ``reaction`` then holds the
wall loads of the new state; the coupled transient applies them to the plate in the
same step (the forces use the mid-step particle and wall velocities, as LIGGGHTS).

Drivers (time loop inside, parallel over cells): ``run_harmonic`` (w = A sin(omega t)),
``run_steady`` (walls held at ``kin``); ``run_prescribed`` (a given motion, serial).
"""

import math

import numpy as np
from numba import njit, prange

# ps fields
X, Y, Z, VX, VY, VZ, WX, WY, WZ, FX, FY, FZ, TX, TY, TZ, RX, RY, RZ, WMASK = range(19)
NF = 19
# cp fields
(RAD, MASS, INVM, INVI, HHEX, HZ, GRAV, SKIN, KN_PP, KN_PW, CN_PP, CN_PW, KT_PP, KT_PW,
 CT_PP, CT_PW, MU_PP, MU_PW, MT_PP, MT_PW, VREG) = range(21)
NCP = 21
# ip fields
NP, NPAIR, MODEL, NBUILD = range(4)
NIP = 4
# en fields
E_WALL, E_DAMP_PP, E_DAMP_PW, E_TAN_PP, E_TAN_PW, E_MAXOVERLAP = range(6)
NE = 6
# stored_energy output fields
S_KIN, S_ROT, S_POT, S_ELN, S_ELT = range(5)
NS = 5
COULOMB, MINDLIN = 0, 1
NWALL = 8
# Coulomb option: the dashpot coefficient mu F_n / |v_t| is capped at
# COULOMB_CAP * (2/7) m* / dt so that slip cannot reverse within a step even with
# several contacts on one particle.
COULOMB_CAP = 0.25

_FM = {"nsz", "arcp", "contract", "afn", "reassoc"}  # fastmath without nnan/ninf
_C30 = math.sqrt(3.0) / 2.0
_S30 = 0.5


@njit(cache=True, nogil=True, fastmath=_FM)
def build_pair_list(c, ps, nl, ip, cp):
    """Rebuild cell `c`'s neighbour list: pairs closer than 2 r + skin."""
    n = ip[c, NP]
    npmax = ps.shape[2]
    reach = 2.0 * cp[c, RAD] + cp[c, SKIN]
    reach2 = reach * reach
    k = 0
    for i in range(n):
        xi = ps[c, X, i]
        yi = ps[c, Y, i]
        zi = ps[c, Z, i]
        row0 = i * npmax - (i * (i + 1)) // 2 - i - 1
        for j in range(i + 1, n):
            dz = ps[c, Z, j] - zi
            if dz * dz >= reach2:
                continue
            dx = ps[c, X, j] - xi
            dy = ps[c, Y, j] - yi
            if dx * dx + dy * dy + dz * dz < reach2:
                nl[c, k, 0] = i
                nl[c, k, 1] = j
                nl[c, k, 2] = row0 + j
                k += 1
        ps[c, RX, i] = xi
        ps[c, RY, i] = yi
        ps[c, RZ, i] = zi
    ip[c, NPAIR] = k
    ip[c, NBUILD] += 1


@njit(cache=True, nogil=True, fastmath=_FM, inline="always")
def _mindlin(hist, c, k, vtx, vty, vtz, nx, ny, nz, fn, sq, q, kts, cts, mu, dt):
    """Cundall-Strack spring capped at mu |F_n|; tangential damping while sticking.

    As LIGGGHTS 3.8 ``tangential history``: the history is projected on the tangent
    plane, the spring force k_t xi is capped (the history rescaled to the cap) and the
    damping -gamma_t v_t is added only when the contact sticks.
    """
    hx = hist[c, k, 0]
    hy = hist[c, k, 1]
    hz = hist[c, k, 2]
    hn = hx * nx + hy * ny + hz * nz
    hx += vtx * dt - hn * nx
    hy += vty * dt - hn * ny
    hz += vtz * dt - hn * nz
    kt = kts * sq
    ftx = -kt * hx
    fty = -kt * hy
    ftz = -kt * hz
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    fc = mu * abs(fn)
    if ft2 > fc * fc:
        s = fc / math.sqrt(ft2)
        ftx *= s
        fty *= s
        ftz *= s
        hx *= s
        hy *= s
        hz *= s
    else:
        gt = cts * q
        ftx -= gt * vtx
        fty -= gt * vty
        ftz -= gt * vtz
    hist[c, k, 0] = hx
    hist[c, k, 1] = hy
    hist[c, k, 2] = hz
    hist[c, k, 3] = 1.0
    return ftx, fty, ftz


@njit(cache=True, nogil=True, fastmath=_FM, inline="always")
def _coulomb(vtx, vty, vtz, fn, mu, mt, vreg, dt):
    """Regularised Coulomb friction -mu |F_n| v_t / max(|v_t|, v_reg), slip-reversal capped."""
    vt = math.sqrt(vtx * vtx + vty * vty + vtz * vtz)
    coef = mu * abs(fn) / max(vt, vreg)
    if dt > 0.0:
        coef = min(coef, COULOMB_CAP * mt / dt)
    return -coef * vtx, -coef * vty, -coef * vtz


@njit(cache=True, nogil=True, fastmath=_FM, inline="always")
def _wall_contact(c, i, wall, nwx, nwy, nwz, s, rx, ry, rz, ps, hist_pw, cp, en, model,
                  wd, sxd, syd, dt, reaction):
    """Force of wall `wall` (inward normal n_w, centre distance s < r) on particle i.

    Adds force and torque to ``ps``, the wall's reaction to ``reaction`` and the
    energy rates (times dt) to ``en``.
    """
    rad = cp[c, RAD]
    delta = rad - s
    # contact point relative to the cell centre, wall velocity there
    qx = rx - s * nwx
    qy = ry - s * nwy
    qz = rz - s * nwz
    vwx = -sxd * qz
    vwy = -syd * qz
    vwz = wd + sxd * qx + syd * qy
    ox = ps[c, WX, i]
    oy = ps[c, WY, i]
    oz = ps[c, WZ, i]
    # particle surface velocity v + omega x (-s n_w), relative to the wall
    vrx = ps[c, VX, i] - s * (oy * nwz - oz * nwy) - vwx
    vry = ps[c, VY, i] - s * (oz * nwx - ox * nwz) - vwy
    vrz = ps[c, VZ, i] - s * (ox * nwy - oy * nwx) - vwz
    vn = -(vrx * nwx + vry * nwy + vrz * nwz)  # approach speed d(delta)/dt
    sq = math.sqrt(delta)
    q = math.sqrt(sq)
    fdamp = cp[c, CN_PW] * q * vn
    fn = cp[c, KN_PW] * delta * sq + fdamp
    vtx = vrx + vn * nwx
    vty = vry + vn * nwy
    vtz = vrz + vn * nwz
    if model == MINDLIN:
        ftx, fty, ftz = _mindlin(hist_pw, c, NWALL * i + wall, vtx, vty, vtz, nwx, nwy, nwz,
                                 fn, sq, q, cp[c, KT_PW], cp[c, CT_PW], cp[c, MU_PW], dt)
    else:
        ftx, fty, ftz = _coulomb(vtx, vty, vtz, fn, cp[c, MU_PW], cp[c, MT_PW], cp[c, VREG], dt)
    fx = fn * nwx + ftx
    fy = fn * nwy + fty
    fz = fn * nwz + ftz
    ps[c, FX, i] += fx
    ps[c, FY, i] += fy
    ps[c, FZ, i] += fz
    # torque (-s n_w) x f_t
    ps[c, TX, i] -= s * (nwy * ftz - nwz * fty)
    ps[c, TY, i] -= s * (nwz * ftx - nwx * ftz)
    ps[c, TZ, i] -= s * (nwx * fty - nwy * ftx)
    en[c, E_DAMP_PW] += fdamp * vn * dt
    en[c, E_TAN_PW] -= (ftx * vtx + fty * vty + ftz * vtz) * dt
    if delta > en[c, E_MAXOVERLAP]:
        en[c, E_MAXOVERLAP] = delta
    # reaction on the wall: -f at q
    reaction[c, 0] -= fz
    reaction[c, 1] -= qy * fz - qz * fy
    reaction[c, 2] -= qz * fx - qx * fz


@njit(cache=True, nogil=True, fastmath=_FM, inline="always")
def _wall_pair(c, i, g, u, lim, h, nx, ny, nz, rx, ry, rz, ps, hist_pw, cp, en, model,
               wd, sxd, syd, dt, reaction):
    """Contact of particle i with wall 2g (u < -lim) or 2g+1 (u > lim); returns its mask bit."""
    if u < -lim:
        _wall_contact(c, i, 2 * g, nx, ny, nz, h + u, rx, ry, rz, ps, hist_pw, cp, en, model,
                      wd, sxd, syd, dt, reaction)
        return 1 << (2 * g)
    if u > lim:
        _wall_contact(c, i, 2 * g + 1, -nx, -ny, -nz, h - u, rx, ry, rz, ps, hist_pw, cp, en,
                      model, wd, sxd, syd, dt, reaction)
        return 1 << (2 * g + 1)
    return 0


@njit(cache=True, nogil=True, fastmath=_FM, inline="always")
def _clear_wall_history(hist_pw, c, i, mask):
    for wall in range(NWALL):
        if mask & (1 << wall):
            r = NWALL * i + wall
            hist_pw[c, r, 0] = 0.0
            hist_pw[c, r, 1] = 0.0
            hist_pw[c, r, 2] = 0.0
            hist_pw[c, r, 3] = 0.0


@njit(cache=True, nogil=True, fastmath=_FM)
def forces_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction):
    """Evaluate forces and torques of cell `c` at its current state.

    ``dt`` (s) advances the Mindlin histories and weights the energy accumulators;
    pass 0 to evaluate without advancing anything.
    """
    n = ip[c, NP]
    model = ip[c, MODEL]
    rad = cp[c, RAD]
    mg = cp[c, MASS] * cp[c, GRAV]
    for i in range(n):
        ps[c, FX, i] = 0.0
        ps[c, FY, i] = 0.0
        ps[c, FZ, i] = -mg
        ps[c, TX, i] = 0.0
        ps[c, TY, i] = 0.0
        ps[c, TZ, i] = 0.0
    diam = 2.0 * rad
    diam2 = diam * diam
    kn = cp[c, KN_PP]
    cn = cp[c, CN_PP]
    kts = cp[c, KT_PP]
    cts = cp[c, CT_PP]
    mu = cp[c, MU_PP]
    mt = cp[c, MT_PP]
    vreg = cp[c, VREG]
    dpp = 0.0
    tpp = 0.0
    maxov = en[c, E_MAXOVERLAP]
    for p in range(ip[c, NPAIR]):
        i = nl[c, p, 0]
        j = nl[c, p, 1]
        dz = ps[c, Z, j] - ps[c, Z, i]
        dx = ps[c, X, j] - ps[c, X, i]
        dy = ps[c, Y, j] - ps[c, Y, i]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= diam2:
            if model == MINDLIN:
                k = nl[c, p, 2]
                if hist_pp[c, k, 3] != 0.0:
                    hist_pp[c, k, 0] = 0.0
                    hist_pp[c, k, 1] = 0.0
                    hist_pp[c, k, 2] = 0.0
                    hist_pp[c, k, 3] = 0.0
            continue
        invd = 1.0 / math.sqrt(d2)
        nx = dx * invd
        ny = dy * invd
        nz = dz * invd
        delta = diam - d2 * invd
        a = rad - 0.5 * delta
        ox = ps[c, WX, i] + ps[c, WX, j]
        oy = ps[c, WY, i] + ps[c, WY, j]
        oz = ps[c, WZ, i] + ps[c, WZ, j]
        vrx = ps[c, VX, i] - ps[c, VX, j] + a * (oy * nz - oz * ny)
        vry = ps[c, VY, i] - ps[c, VY, j] + a * (oz * nx - ox * nz)
        vrz = ps[c, VZ, i] - ps[c, VZ, j] + a * (ox * ny - oy * nx)
        vn = vrx * nx + vry * ny + vrz * nz  # approach speed d(delta)/dt
        sq = math.sqrt(delta)
        q = math.sqrt(sq)
        fdamp = cn * q * vn
        fn = kn * delta * sq + fdamp
        vtx = vrx - vn * nx
        vty = vry - vn * ny
        vtz = vrz - vn * nz
        if model == MINDLIN:
            ftx, fty, ftz = _mindlin(hist_pp, c, nl[c, p, 2], vtx, vty, vtz, nx, ny, nz,
                                     fn, sq, q, kts, cts, mu, dt)
        else:
            ftx, fty, ftz = _coulomb(vtx, vty, vtz, fn, mu, mt, vreg, dt)
        dpp += fdamp * vn
        tpp -= ftx * vtx + fty * vty + ftz * vtz
        fx = -fn * nx + ftx
        fy = -fn * ny + fty
        fz = -fn * nz + ftz
        ps[c, FX, i] += fx
        ps[c, FY, i] += fy
        ps[c, FZ, i] += fz
        ps[c, FX, j] -= fx
        ps[c, FY, j] -= fy
        ps[c, FZ, j] -= fz
        tx = a * (ny * ftz - nz * fty)
        ty = a * (nz * ftx - nx * ftz)
        tz = a * (nx * fty - ny * ftx)
        ps[c, TX, i] += tx
        ps[c, TY, i] += ty
        ps[c, TZ, i] += tz
        ps[c, TX, j] += tx
        ps[c, TY, j] += ty
        ps[c, TZ, j] += tz
        if delta > maxov:
            maxov = delta

    # walls
    w = kin[c, 0]
    sx = kin[c, 1]
    sy = kin[c, 2]
    wd = kin[c, 3]
    sxd = kin[c, 4]
    syd = kin[c, 5]
    cf = 1.0 / math.sqrt(1.0 + sx * sx + sy * sy)
    n0x = -sx * cf
    n0y = -sy * cf
    n0z = cf
    e1 = sy
    c1 = 1.0 / math.sqrt(1.0 + e1 * e1)
    n1x = 0.0
    n1y = c1
    n1z = e1 * c1
    e2 = _C30 * sx + _S30 * sy
    c2 = 1.0 / math.sqrt(1.0 + e2 * e2)
    n2x = _C30 * c2
    n2y = _S30 * c2
    n2z = e2 * c2
    e3 = _C30 * sx - _S30 * sy
    c3 = 1.0 / math.sqrt(1.0 + e3 * e3)
    n3x = _C30 * c3
    n3y = -_S30 * c3
    n3z = e3 * c3
    hz = cp[c, HZ]
    hh = cp[c, HHEX]
    limz = hz - rad
    limh = hh - rad
    # loads of the previous state, for the trapezoidal wall work below
    r0 = reaction[c, 0]
    r1 = reaction[c, 1]
    r2 = reaction[c, 2]
    reaction[c, 0] = 0.0
    reaction[c, 1] = 0.0
    reaction[c, 2] = 0.0
    en[c, E_DAMP_PP] += dpp * dt
    en[c, E_TAN_PP] += tpp * dt
    en[c, E_MAXOVERLAP] = maxov
    for i in range(n):
        rx = ps[c, X, i]
        ry = ps[c, Y, i]
        rz = ps[c, Z, i] - w
        u0 = n0x * rx + n0y * ry + n0z * rz
        u1 = n1y * ry + n1z * rz
        u2 = n2x * rx + n2y * ry + n2z * rz
        u3 = n3x * rx + n3y * ry + n3z * rz
        old = int(ps[c, WMASK, i])
        if abs(u0) < limz and abs(u1) < limh and abs(u2) < limh and abs(u3) < limh:
            if old != 0:
                if model == MINDLIN:
                    _clear_wall_history(hist_pw, c, i, old)
                ps[c, WMASK, i] = 0.0
            continue
        mask = _wall_pair(c, i, 0, u0, limz, hz, n0x, n0y, n0z, rx, ry, rz, ps, hist_pw, cp, en,
                          model, wd, sxd, syd, dt, reaction)
        mask |= _wall_pair(c, i, 1, u1, limh, hh, n1x, n1y, n1z, rx, ry, rz, ps, hist_pw, cp, en,
                           model, wd, sxd, syd, dt, reaction)
        mask |= _wall_pair(c, i, 2, u2, limh, hh, n2x, n2y, n2z, rx, ry, rz, ps, hist_pw, cp, en,
                           model, wd, sxd, syd, dt, reaction)
        mask |= _wall_pair(c, i, 3, u3, limh, hh, n3x, n3y, n3z, rx, ry, rz, ps, hist_pw, cp, en,
                           model, wd, sxd, syd, dt, reaction)
        ended = old & ~mask
        if ended != 0 and model == MINDLIN:
            _clear_wall_history(hist_pw, c, i, ended)
        ps[c, WMASK, i] = float(mask)
    # work of the walls on the particles over the step, -(Fz dw + Mx dROTX + My dROTY) with
    # ROTX = dw/dy, ROTY = -dw/dx: the loads of the previous and the new state averaged
    # (trapezoid), as the two half kicks of the step receive them; the new loads alone (a
    # rectangle rule) would leave an O(dt) error in the energy balance.
    en[c, E_WALL] += 0.5 * dt * (-wd * (r0 + reaction[c, 0]) - syd * (r1 + reaction[c, 1])
                                 + sxd * (r2 + reaction[c, 2]))


@njit(cache=True, nogil=True, fastmath=_FM)
def step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction):
    """Advance cell `c` by one velocity-Verlet step of `dt` (s); see the module docstring."""
    n = ip[c, NP]
    hkm = 0.5 * dt * cp[c, INVM]
    hki = 0.5 * dt * cp[c, INVI]
    half = 0.5 * cp[c, SKIN]
    lim2 = half * half
    moved = 0.0
    for i in range(n):
        vx = ps[c, VX, i] + hkm * ps[c, FX, i]
        vy = ps[c, VY, i] + hkm * ps[c, FY, i]
        vz = ps[c, VZ, i] + hkm * ps[c, FZ, i]
        ps[c, VX, i] = vx
        ps[c, VY, i] = vy
        ps[c, VZ, i] = vz
        ps[c, WX, i] += hki * ps[c, TX, i]
        ps[c, WY, i] += hki * ps[c, TY, i]
        ps[c, WZ, i] += hki * ps[c, TZ, i]
        x = ps[c, X, i] + dt * vx
        y = ps[c, Y, i] + dt * vy
        z = ps[c, Z, i] + dt * vz
        ps[c, X, i] = x
        ps[c, Y, i] = y
        ps[c, Z, i] = z
        dx = x - ps[c, RX, i]
        dy = y - ps[c, RY, i]
        dz = z - ps[c, RZ, i]
        moved = max(moved, dx * dx + dy * dy + dz * dz)
    if moved > lim2:
        build_pair_list(c, ps, nl, ip, cp)
    forces_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)
    for i in range(n):
        ps[c, VX, i] += hkm * ps[c, FX, i]
        ps[c, VY, i] += hkm * ps[c, FY, i]
        ps[c, VZ, i] += hkm * ps[c, FZ, i]
        ps[c, WX, i] += hki * ps[c, TX, i]
        ps[c, WY, i] += hki * ps[c, TY, i]
        ps[c, WZ, i] += hki * ps[c, TZ, i]


@njit(cache=True, nogil=True, parallel=True)
def step_cells(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction):
    """Advance every cell by one step of `dt` (s), in parallel over cells."""
    for c in prange(ps.shape[0]):
        step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)


@njit(cache=True, nogil=True)
def init_cells(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction):
    """Build neighbour lists and evaluate the forces of the initial state (no time advance)."""
    for c in range(ps.shape[0]):
        build_pair_list(c, ps, nl, ip, cp)
        forces_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, 0.0, reaction)


@njit(cache=True, nogil=True, parallel=True)
def run_harmonic(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction, amp, omega, step0,
                 nsteps, dt, proj):
    """Advance every cell `nsteps` steps under w = amp sin(omega t), t = step * dt.

    Cells run independently (parallel over cells, time loop inside).  ``proj``
    (ncell, 3) accumulates the integrals of Fz sin(omega t), Fz cos(omega t) and Fz
    over time (N s) for the first-harmonic wall force.
    """
    for c in prange(ps.shape[0]):
        kin[c, 1] = 0.0
        kin[c, 2] = 0.0
        kin[c, 4] = 0.0
        kin[c, 5] = 0.0
        p0 = proj[c, 0]  # accumulated in registers: no per-step stores to rows shared between threads
        p1 = proj[c, 1]
        p2 = proj[c, 2]
        for s in range(nsteps):
            t1 = (step0 + s + 1) * dt
            th = t1 - 0.5 * dt
            sn = math.sin(omega * t1)
            kin[c, 0] = amp * sn
            kin[c, 3] = amp * omega * math.cos(omega * th)
            step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)
            fz = reaction[c, 0] * dt
            p0 += fz * sn
            p1 += fz * math.cos(omega * t1)
            p2 += fz
        proj[c, 0] = p0
        proj[c, 1] = p1
        proj[c, 2] = p2


@njit(cache=True, nogil=True, parallel=True)
def run_steady(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction, nsteps, dt):
    """Advance every cell `nsteps` steps with its walls held at ``kin`` (rates as given)."""
    for c in prange(ps.shape[0]):
        for _ in range(nsteps):
            step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)


@njit(cache=True, nogil=True)
def run_prescribed(ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction, kin_series, dt,
                   reaction_series):
    """Advance every cell through ``kin_series`` (nsteps, 6), the same motion for all cells.

    Row s holds the kinematics of step s (layout of ``kin``); the reactions are written
    to ``reaction_series`` (nsteps, ncell, 3).  Serial over cells (tests, short runs).
    """
    for c in range(ps.shape[0]):
        for s in range(kin_series.shape[0]):
            for k in range(6):
                kin[c, k] = kin_series[s, k]
            step_cell(c, ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction)
            for k in range(3):
                reaction_series[s, c, k] = reaction[c, k]


@njit(cache=True, nogil=True)
def stored_energy(ps, hist_pp, hist_pw, nl, ip, cp, kin, out):
    """Write per-cell kinetic, rotational, gravitational and elastic energies (J) to ``out``.

    ``out`` (ncell, NS): S_KIN translational, S_ROT rotational, S_POT m g z (z inertial),
    S_ELN Hertz normal (2/5) k_n d^(5/2), S_ELT tangential springs |f_s|^2 / (2 k_t)
    with f_s = k_t xi (Mindlin only).  Call it at the state written by a step.
    """
    for c in range(ps.shape[0]):
        n = ip[c, NP]
        rad = cp[c, RAD]
        m = cp[c, MASS]
        inertia = 1.0 / cp[c, INVI]
        ek = 0.0
        er = 0.0
        ep = 0.0
        for i in range(n):
            ek += ps[c, VX, i] ** 2 + ps[c, VY, i] ** 2 + ps[c, VZ, i] ** 2
            er += ps[c, WX, i] ** 2 + ps[c, WY, i] ** 2 + ps[c, WZ, i] ** 2
            ep += ps[c, Z, i]
        eln = 0.0
        elt = 0.0
        diam = 2.0 * rad
        for p in range(ip[c, NPAIR]):
            i = nl[c, p, 0]
            j = nl[c, p, 1]
            d = math.sqrt((ps[c, X, j] - ps[c, X, i]) ** 2 + (ps[c, Y, j] - ps[c, Y, i]) ** 2
                          + (ps[c, Z, j] - ps[c, Z, i]) ** 2)
            if d < diam:
                delta = diam - d
                eln += 0.4 * cp[c, KN_PP] * delta ** 2.5
                k = nl[c, p, 2]
                if ip[c, MODEL] == MINDLIN and hist_pp[c, k, 3] != 0.0:
                    kt = cp[c, KT_PP] * math.sqrt(delta)
                    elt += 0.5 * kt * (hist_pp[c, k, 0] ** 2 + hist_pp[c, k, 1] ** 2
                                       + hist_pp[c, k, 2] ** 2)
        normals = wall_normals(kin[c, 1], kin[c, 2])
        for i in range(n):
            rx = ps[c, X, i]
            ry = ps[c, Y, i]
            rz = ps[c, Z, i] - kin[c, 0]
            for wall in range(NWALL):
                h = cp[c, HZ] if wall < 2 else cp[c, HHEX]
                s = h + normals[wall, 0] * rx + normals[wall, 1] * ry + normals[wall, 2] * rz
                if s < rad:
                    delta = rad - s
                    eln += 0.4 * cp[c, KN_PW] * delta ** 2.5
                    r = NWALL * i + wall
                    if ip[c, MODEL] == MINDLIN and hist_pw[c, r, 3] != 0.0:
                        kt = cp[c, KT_PW] * math.sqrt(delta)
                        elt += 0.5 * kt * (hist_pw[c, r, 0] ** 2 + hist_pw[c, r, 1] ** 2
                                           + hist_pw[c, r, 2] ** 2)
        out[c, S_KIN] = 0.5 * m * ek
        out[c, S_ROT] = 0.5 * inertia * er
        out[c, S_POT] = m * cp[c, GRAV] * ep
        out[c, S_ELN] = eln
        out[c, S_ELT] = elt


@njit(cache=True, nogil=True)
def wall_normals(sx, sy):
    """Inward unit normals (8, 3) of the walls for slopes dw/dx = `sx`, dw/dy = `sy`."""
    out = np.empty((NWALL, 3))
    cf = 1.0 / math.sqrt(1.0 + sx * sx + sy * sy)
    base = ((0.0, 0.0), (0.0, 1.0), (_C30, _S30), (_C30, -_S30))
    for g in range(4):
        if g == 0:
            vx, vy, vz = -sx * cf, -sy * cf, cf
        else:
            cx, cy = base[g]
            e = cx * sx + cy * sy
            cg = 1.0 / math.sqrt(1.0 + e * e)
            vx, vy, vz = cx * cg, cy * cg, e * cg
        out[2 * g, 0] = vx
        out[2 * g, 1] = vy
        out[2 * g, 2] = vz
        out[2 * g + 1, 0] = -vx
        out[2 * g + 1, 1] = -vy
        out[2 * g + 1, 2] = -vz
    return out
