"""Harmonic balance of the modal plate with describing-function cells (fidelity L1).

At each excitation frequency ``w`` the base moves with complex acceleration amplitude
``A_b`` (real: the phase reference) and every quantity is one harmonic.  Each patch is
sampled by ``n_side x n_side`` representative points at the centres of equal
sub-squares; each point stands for its share of the patch's cells and loads the plate
with ``f_p = -D_p a_p``, the cells' dynamic mass times the local absolute
acceleration, ``D_p = n_p m (mu - i kappa)(|a_p|/g, f)`` from the maps
(:mod:`hcdamp.dem.coupling.surrogate`).  With ``H_k = Omega_k^2 - w^2 + 2 i zeta_k Omega_k w``
the modal equations (docs/theory.md, "The plate") give::

    H Q = -Gamma A_b + Phi_P^T f,      a_P = A_b - w^2 Phi_P Q,

so that, eliminating Q, the point accelerations solve a small ``P x P`` system::

    (I - G D(|a|)) a = a_0,    G = w^2 Phi_P H^-1 Phi_P^T,   a_0 = A_b (1 + w^2 Phi_P H^-1 Gamma).

The amplitudes ``|a_p|`` are found by Newton's method on ``log|a|`` with the exact
Jacobian (the maps are bilinear in log-amplitude), vectorised over all frequencies,
from two starts: the rigid-mass solution (the L0 limit, low branch) and the bare-plate
amplitude (high branch).  Where both converge to different amplitudes the response is
multi-valued; the branch followed is the one continuous with the lower frequency (a
sweep up, like the paper's test), and ``branches`` says 2 there.  Frequencies that do
not converge are flagged and warned about, never silently returned.

Assumptions: those of the maps (vertical harmonic wall motion, wall tilt neglected,
single harmonic, gravity) plus superposition of modes at one frequency, the cells at
a point all moving with that point's amplitude, and no interaction between cells.
Where the single harmonic fails, measured against L2: a flying bed's wall force has a
strong second harmonic, and where ``2 f`` falls on a lightly damped mode that the patch
drives (the low flank of (3,1) on (3,3) at 75% fill) the coupled bed dissipates less and
L1 over-damps by about 20%; with that mode damped, L1 and L2 agree within 2%
(BENCHMARKS.md, session 4).  ``solve_scene(..., harmonics=2)`` adds the second harmonic
(:mod:`hcdamp.dem.coupling.two_harmonic`), which brings that case within 5% of L2.
"""

import time
import warnings

import numpy as np
import xarray as xr

from hcdamp.data.datasets.frf import make_frf
from hcdamp.data.errors import InputError
from hcdamp.data.constants import G
from hcdamp.dem.coupling.receptance import linear_points, plate_receptance, plate_response
from hcdamp.dem.coupling.surrogate import DescribingFunction

#: Default representative points per patch side (n_side^2 points per patch).
DEFAULT_POINTS_PER_SIDE = 4


def patch_points(patches, n_side=DEFAULT_POINTS_PER_SIDE):
    """Representative points of patches: centres of ``n_side x n_side`` equal sub-squares.

    Parameters
    ----------
    patches : sequence of dem.coupling.scene.Patch
    n_side : int
        Points per side of each patch.

    Returns
    -------
    xarray.Dataset
        Over ``point``: coords ``x``, ``y`` (m), ``patch`` (index), ``cells`` (cells
        each point stands for) and ``particle_mass_kg`` (particle mass it carries).
    """
    if not (isinstance(n_side, (int, np.integer)) and n_side >= 1):
        raise InputError(f"points per patch side must be a positive integer, got {n_side!r}")
    from hcdamp.dem.coupling.surrogate import particle_mass_kg

    xs, ys, idx, cells, mass = [], [], [], [], []
    s = (np.arange(n_side) + 0.5) / n_side - 0.5
    for i, p in enumerate(patches):
        (cx, cy), (a, b) = p.centre, p.size
        gx, gy = np.meshgrid(cx + a * s, cy + b * s, indexing="ij")
        share = p.cells / n_side**2
        xs += list(gx.ravel())
        ys += list(gy.ravel())
        idx += [i] * n_side**2
        cells += [share] * n_side**2
        mass += [share * p.particles_per_cell * particle_mass_kg(p.material)] * n_side**2
    return xr.Dataset(
        coords={
            "point": np.arange(len(xs)),
            "x": ("point", np.array(xs), {"units": "m"}),
            "y": ("point", np.array(ys), {"units": "m"}),
            "patch": ("point", np.array(idx, dtype=int)),
            "cells": ("point", np.array(cells), {"units": "1", "long_name": "cells each point stands for"}),
            "particle_mass_kg": ("point", np.array(mass), {"units": "kg"}),
        }
    )


def _dynamic_mass(functions, group, mass, u, freq):
    """``D (F, P)`` in kg and ``dD/du`` in kg/g for amplitudes `u` (g) at `freq` (Hz)."""
    D = np.empty(u.shape, complex)
    dD = np.empty(u.shape, complex)
    for g, fn in enumerate(functions):
        cols = np.flatnonzero(group == g)
        if cols.size == 0:
            continue
        v, d = fn.dynamic_mass_ratio(u[:, cols], freq[:, None])
        D[:, cols] = v * mass[cols]
        dD[:, cols] = d * mass[cols]
    return D, dD


def _newton(Gm, a0, functions, group, mass, freq, u0, tol, max_iter):
    """Vectorised damped Newton on ``log|a|``; returns (u, a, converged, iterations)."""
    nf, npnt = a0.shape
    eye = np.eye(npnt)
    conv = np.zeros(nf, bool)
    iters = np.full(nf, max_iter)
    a = np.array(a0)

    def evaluate(v, rows):
        u = np.exp(v)
        D, dD = _dynamic_mass(functions, group, mass, u, freq[rows])
        A = eye[None] - Gm[rows] * D[:, None, :]
        X = np.linalg.solve(A, np.concatenate([a0[rows, :, None], Gm[rows]], axis=2))
        ar = X[:, :, 0]
        return dict(v=v, u=u, a=ar, S=X[:, :, 1:], dD=dD, r=np.log(np.abs(ar) / G) - v)

    rows = np.arange(nf)
    st = evaluate(np.log(np.maximum(u0, 1e-12)), rows)
    for it in range(max_iter + 1):
        res = np.abs(st["r"]).max(axis=1)
        done = res < tol
        a[rows[done]] = st["a"][done]
        conv[rows[done]] = True
        iters[rows[done]] = it
        if done.all() or it == max_iter:
            a[rows[~done]] = st["a"][~done]
            break
        rows, res = rows[~done], res[~done]
        st = {k: x[~done] for k, x in st.items()}
        # J_ij = u_j Re(S_ij a_j dD_j / a_i) - delta_ij
        J = ((st["u"] * st["dD"] * st["a"])[:, None, :] * st["S"] / st["a"][:, :, None]).real - eye[None]
        step = np.clip(-np.linalg.solve(J, st["r"][:, :, None])[:, :, 0], -1.0, 1.0)
        trial = evaluate(st["v"] + step, rows)
        lam = 1.0
        for _ in range(6):  # backtracking on the max-norm residual, only where it got worse
            worse = np.flatnonzero(np.abs(trial["r"]).max(axis=1) >= res)
            if worse.size == 0:
                break
            lam /= 2
            sub = evaluate(st["v"][worse] + lam * step[worse], rows[worse])
            for k in trial:
                trial[k][worse] = sub[k]
        st = trial
    return np.abs(a) / G, a, conv, iters


def harmonic_balance(modes, phi_points, phi_sensors, points, maps, frequency_hz, base_accel_g=0.5,
                     tol=1e-6, max_iter=60, bound="mean", sensor_names=None):
    """Solve the plate with describing-function cells at each frequency.

    Parameters
    ----------
    modes : xarray.Dataset
        Retained modes (:func:`hcdamp.dem.coupling.modal.retained_modes`): ``frequency``
        (Hz), ``damping_ratio``, ``participation`` (sqrt(kg)), mass-normalised.
    phi_points : numpy.ndarray
        ``(P, K)`` modal deflection rows at the representative points, m/sqrt(kg).
    phi_sensors : numpy.ndarray
        ``(S, K)`` rows at the sensors.
    points : xarray.Dataset
        :func:`patch_points` output (``patch`` index into `maps`, ``particle_mass_kg``).
    maps : sequence of xarray.Dataset
        One describing-function map per patch.
    frequency_hz : array_like
        Excitation frequencies, Hz (ascending; 0.5 Hz steps for the paper's FRFs).
    base_accel_g : float
        Peak base acceleration, g (0.5 g in the paper).
    tol : float
        Convergence tolerance on ``max |log|a| - log u|``.
    max_iter : int
        Newton iterations per start.
    bound : {"mean", "lo", "hi"}
        Damping estimate of the maps (their CI ends bound the result's uncertainty).
    sensor_names : sequence of str, optional
        Names of the sensor rows.

    Returns
    -------
    xarray.Dataset
        FRF schema: ``frf(frequency, response, reference="base")`` complex
        transmissibility (g/g), ``coherence`` (1); plus ``cell_accel(frequency, point)``
        (g, amplitude), ``modal(frequency, mode)`` complex modal amplitude per unit
        base acceleration, ``dynamic_mass(frequency, point)`` (kg), ``converged``,
        ``iterations``, ``branches`` over frequency; point coords ``point_x``, ``point_y`` (m),
        ``patch``, ``cells``, ``particle_mass_kg``; attrs with the particle mass and cells per
        point, the assumptions and the cost.  Built by :func:`hcdamp.data.datasets.frf.make_frf`.

    Warns
    -----
    RuntimeWarning
        If some frequencies do not converge, or the solution leaves a map's range.
    """
    t0 = time.process_time()
    f = np.asarray(frequency_hz, float)
    if f.ndim != 1 or f.size == 0 or np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise InputError("frequencies must be positive and ascending")
    if not base_accel_g > 0:
        raise InputError(f"base acceleration must be positive (g), got {base_accel_g!r}")
    phi_p = np.asarray(phi_points, float)
    phi_s = np.asarray(phi_sensors, float)
    K = modes.sizes["mode"]
    group = points["patch"].values
    if phi_p.shape != (points.sizes["point"], K) or phi_s.ndim != 2 or phi_s.shape[1] != K:
        raise InputError("modal rows must be (points, modes) and (sensors, modes)")
    if group.max(initial=-1) >= len(maps):
        raise InputError(f"{group.max() + 1} patches need as many maps, got {len(maps)}")
    functions = [DescribingFunction(m, bound=bound) for m in maps]
    mcell = np.array([fn.mass_kg for fn in functions])
    mass = points["particle_mass_kg"].values
    w = 2 * np.pi * f
    Ab = base_accel_g * G
    Hinv, Gm, a0 = plate_receptance(modes, phi_p, w, Ab)
    if mass.size:
        u, a, conv, iters, branches = _solve_branches(Gm, a0, mass, functions, group, f, tol, max_iter)
    else:  # bare plate: nothing to iterate
        u, a = np.zeros((f.size, 0)), np.zeros((f.size, 0), complex)
        conv, iters, branches = np.ones(f.size, bool), np.zeros(f.size, int), np.ones(f.size, int)
    D, _ = _dynamic_mass(functions, group, mass, u, f)
    Q, a_s = plate_response(modes, Hinv, w, Ab, D * a, phi_p, phi_s)
    _warn(f, conv, u, functions, group)
    names = list(sensor_names) if sensor_names is not None else [f"s{i}" for i in range(phi_s.shape[0])]
    H = (a_s / Ab)[:, :, None]
    ds = make_frf(
        H, f, names, ["base"], function="transmissibility", units="g/g", estimator="harmonic-balance",
        coherence=np.ones(H.shape), resolution=float(np.median(np.diff(f))) if f.size > 1 else None,
        data_vars={
            "cell_accel": (("frequency", "point"), u, {"units": "g", "long_name": "peak cell acceleration"}),
            "dynamic_mass": (("frequency", "point"), D,
                             {"units": "kg", "long_name": "m_eq - i c_eq / omega of the point's cells"}),
            "modal": (("frequency", "mode"), Q / Ab, {"units": "sqrt(kg) s^2", "long_name": "Q / A_b"}),
            "converged": ("frequency", conv),
            "iterations": ("frequency", iters),
            "branches": ("frequency", branches.astype(int)),
        },
        coords={
            "mode": modes["mode"].values,
            "label": ("mode", modes["label"].values),
            # the points' positions are point_x, point_y: x, y of an FRF are the responses' (the contract)
            "point_x": ("point", points["x"].values, points["x"].attrs),
            "point_y": ("point", points["y"].values, points["y"].attrs),
            **{k: ("point", points[k].values, points[k].attrs) for k in ("point", "patch", "cells", "particle_mass_kg")},
        },
        attrs={
            "fidelity": "L1",
            "base_accel_g": float(base_accel_g),
            "map_bound": bound,
            "particle_mass_kg": float(mass.sum()),
            "particle_mass_per_cell_kg": [float(x) for x in mcell],
            "cells_per_point": [float(x) for x in np.unique(points["cells"].values)],
            "n_points": int(points.sizes["point"]),
            "n_modes": int(K),
            "converged_all": int(conv.all()),
            "cpu_s": time.process_time() - t0,
            "assumptions": (
                "single harmonic, modes superposed at one frequency; vertical wall motion only (tilt neglected); "
                "each point's cells move with the point's amplitude; maps: " + (maps[0].attrs.get("assumptions", "") if maps else "none")
            ),
        },
        source="L1 harmonic balance",
    )
    ds["frf"].attrs.update(units="g/g", long_name="transmissibility")
    return ds


def _solve_branches(Gm, a0, mass, functions, group, f, tol, max_iter, probe_iter=20):
    """Newton from the rigid-mass solution; neighbours' solutions where it fails; bare-plate probe.

    Returns (u, a, converged, iterations, branches) with ``branches`` 2 where the
    bare-plate start converges to another solution than the rigid start.
    """
    a_rigid = linear_points(Gm, np.broadcast_to(mass, a0.shape), a0)
    u, a, conv, iters = _newton(Gm, a0, functions, group, mass, f, np.abs(a_rigid) / G, tol, max_iter)
    for _ in range(3):  # continuation: restart failures from the nearest converged neighbour
        bad = np.flatnonzero(~conv)
        good = np.flatnonzero(conv)
        if bad.size == 0 or good.size == 0:
            break
        for side in (-1, 1):
            bad = np.flatnonzero(~conv)
            if bad.size == 0:
                break
            pos = np.clip(np.searchsorted(good, bad) + (side if side < 0 else 0), 0, good.size - 1)
            nb = good[pos]
            ub, ab, cb, ib = _newton(Gm[bad], a0[bad], functions, group, mass, f[bad], u[nb], tol, max_iter)
            u[bad], a[bad], conv[bad], iters[bad] = ub, ab, cb, iters[bad] + ib
    # a second branch can only exist where the bare plate responds very differently
    branches = np.ones(f.size, int)
    probe = np.flatnonzero(np.abs(np.log(np.abs(a0) / (u * G))).max(axis=1) > 0.5)
    if probe.size:
        u2, a2, c2, _ = _newton(Gm[probe], a0[probe], functions, group, mass, f[probe], np.abs(a0[probe]) / G,
                                tol, probe_iter)
        other = c2 & (np.abs(np.log(u2 / u[probe])).max(axis=1) > 1e-3)
        branches[probe[other]] = 2
        use = other | (~conv[probe] & c2)
        for j in np.flatnonzero(use):  # sweep up: keep the branch continuous with the lower frequency
            k = probe[j]
            if not conv[k] or (k > 0 and np.abs(np.log(u2[j] / u[k - 1])).max() < np.abs(np.log(u[k] / u[k - 1])).max()):
                u[k], a[k], conv[k] = u2[j], a2[j], True
    return u, a, conv, iters, branches


def _warn(f, conv, u, functions, group):
    if not conv.all():
        bad = f[~conv]
        warnings.warn(
            f"harmonic balance did not converge at {bad.size} of {f.size} frequencies "
            f"({bad.min():g}-{bad.max():g} Hz): those FRF values are not a solution (see 'converged')",
            RuntimeWarning, stacklevel=3,
        )
    for g, fn in enumerate(functions):
        hi = fn.accel_range_g[1]
        uu = u[:, group == g]
        if uu.size and uu.max() > hi:
            warnings.warn(
                f"patch {g}: cells reach {uu.max():.3g} g, beyond the map's largest {hi:g} g: "
                f"the describing function is extrapolated (held at {hi:g} g)", RuntimeWarning, stacklevel=3,
            )
        fhi = fn.frequency_range_hz[1]
        if f.max() > fhi * 1.2:
            warnings.warn(
                f"patch {g}: frequencies up to {f.max():g} Hz exceed the map's {fhi:g} Hz "
                f"by more than 20%: held at {fhi:g} Hz", RuntimeWarning, stacklevel=3,
            )


def equivalent_modes(modes, phi_points, solution, targets, max_iter=30):
    """Modal frequency and damping of the plate + cells linearised at resonance.

    For each target mode, starting from its frequency with the particles rigidly
    attached, the cells' equivalent mass and damping at the current frequency (and
    the amplitude the harmonic balance found there) are frozen and the damped
    eigenproblem ``(I + Phi_P^T m_eq Phi_P) q'' + (2 zeta Omega + Phi_P^T c_eq Phi_P) q'
    + Omega^2 q = 0`` is solved; the eigenfrequency becomes the next frequency until it
    repeats (the resonance where the linearised system is tuned to its own excitation).
    A dem-internal check of the EMA of the FRFs, which is what a test would use.

    Parameters
    ----------
    modes : xarray.Dataset
        Retained modes.
    phi_points : numpy.ndarray
        ``(P, K)`` rows at the points.
    solution : xarray.Dataset
        :func:`harmonic_balance` output.
    targets : sequence of int
        Positions (0-based) of the modes to report in `modes`.
    max_iter : int
        Frequency iterations.

    Returns
    -------
    xarray.Dataset
        Over ``mode`` (the targets): ``frequency`` (Hz, undamped natural frequency of
        the linearised system), ``damping_ratio``, ``rigid_frequency`` (Hz, particles
        rigidly attached: the L0 value) and ``cell_accel`` (g, largest cell amplitude
        there); ``resolved`` is False where the iteration did not settle (warned).
    """
    f = solution["frequency"].values
    Om = 2 * np.pi * modes["frequency"].values
    zeta = modes["damping_ratio"].values
    K = Om.size
    P = np.asarray(phi_points, float)
    mass = solution["particle_mass_kg"].values
    Dsol = solution["dynamic_mass"].values
    out = {k: [] for k in ("frequency", "damping_ratio", "rigid_frequency", "cell_accel", "resolved")}
    step = np.median(np.diff(f)) if f.size > 1 else 1.0

    def eig(m_eq, c_eq, ref):
        """The eigenpair closest in shape to `ref` (modal coordinates; an int k: the k-th bare mode)."""
        M = np.eye(K) + P.T @ (m_eq[:, None] * P)
        C = np.diag(2 * zeta * Om) + P.T @ (c_eq[:, None] * P)
        lam, vec = _quadratic_eig(M, C, np.diag(Om**2))
        vec = vec / np.linalg.norm(vec, axis=0)
        if isinstance(ref, (int, np.integer)):
            j = np.argmax(np.abs(vec[ref]))
        else:
            j = np.argmax(np.abs(ref.conj() @ vec))
        return np.abs(lam[j]) / (2 * np.pi), -lam[j].real / np.abs(lam[j]), vec[:, j]

    for k in targets:
        f_rigid, _, v = eig(mass, np.zeros_like(mass), k)
        fc, z, resolved, seen = f_rigid, np.nan, False, []
        for _ in range(max_iter):
            i = int(np.argmin(np.abs(f - fc)))
            if i in seen:  # repeats (or cycles between neighbouring lines)
                resolved = abs(f[i] - fc) <= 2 * step or seen[-1] == i
                break
            seen.append(i)
            fc, z, v = eig(Dsol[i].real, -Dsol[i].imag * 2 * np.pi * f[i], v)  # follow the shape
        if not resolved or not (f[0] <= fc <= f[-1]):
            resolved = False
            warnings.warn(f"mode {modes['label'].values[k]}: the resonance of the linearised cells did not "
                          f"settle inside the solved band (last {fc:.1f} Hz)", RuntimeWarning, stacklevel=2)
        i = int(np.argmin(np.abs(f - fc)))
        out["frequency"].append(fc)
        out["damping_ratio"].append(z)
        out["rigid_frequency"].append(f_rigid)
        out["cell_accel"].append(float(solution["cell_accel"].values[i].max(initial=0.0)))
        out["resolved"].append(bool(resolved))
    return xr.Dataset(
        {
            "frequency": ("mode", out["frequency"], {"units": "Hz"}),
            "damping_ratio": ("mode", out["damping_ratio"], {"units": "1"}),
            "rigid_frequency": ("mode", out["rigid_frequency"], {"units": "Hz"}),
            "cell_accel": ("mode", out["cell_accel"], {"units": "g"}),
            "resolved": ("mode", out["resolved"]),
        },
        coords={"mode": modes["mode"].values[list(targets)], "label": ("mode", modes["label"].values[list(targets)])},
        attrs={"method": "damped eigenvalues of the plate with cells linearised at the resonance amplitude"},
    )


def _quadratic_eig(M, C, Kmat):
    """Eigenvalues with Im > 0 and modal-coordinate eigenvectors of ``(lam^2 M + lam C + K) x = 0``."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kmat, -Minv @ C]])
    lam, vec = np.linalg.eig(A)
    keep = lam.imag > 0
    return lam[keep], vec[:n, keep]


def target_modes(modes, labels):
    """0-based positions in `modes` of the (m,n) `labels` that are retained (lowest first)."""
    found = list(modes["label"].values)
    return [found.index(lab) for lab in labels if lab in found]


def frequency_lines(exc, resolution_hz):
    """The lines L1 solves a scene's excitation at, Hz: a stepped sine's own frequencies (sorted),
    else ``low, low + resolution_hz, ...`` up to and including ``high``, never beyond it.

    (:func:`hcdamp.dem.coupling.excitation.band_lines`, the FRF lines of a recording, may end up
    to half a line above ``high``.)
    """
    if exc.kind == "stepped-sine":
        return np.sort(np.asarray(exc.frequencies_hz, float))
    lo, hi = sorted((exc.f0_hz, exc.f1_hz))
    return np.arange(lo, hi + 1e-9, resolution_hz)


def solve_scene(scene, maps=None, frequency_hz=None, n_side=DEFAULT_POINTS_PER_SIDE, bound="mean", build=False,
                plate_and_modes=None, resolution_hz=0.5, harmonics=1, maps_2h=None):
    """L1 for a scene: harmonic balance of its modal plate with the patches' maps.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
        Its excitation must be a sweep or stepped sine (the describing function is
        harmonic); ``amplitude_g`` is the base amplitude, ``f0_hz..f1_hz`` the band.
    maps : sequence of xarray.Dataset, optional
        One map per patch with particles (default: :func:`hcdamp.dem.coupling.surrogate.load_map`
        for each patch's fill, material and the scene's contact model).
    frequency_hz : array_like, optional
        Frequencies (default: the excitation band at `resolution_hz`; the stepped-sine
        frequencies for a stepped sine).
    n_side : int
        Representative points per patch side.
    bound : {"mean", "lo", "hi"}
        Map damping estimate.
    build : bool
        Build missing maps (minutes) instead of failing.
    plate_and_modes : tuple, optional
        ``(plate, modes)`` from :func:`hcdamp.dem.coupling.modal.modal_plate` to reuse.
    resolution_hz : float
        Default frequency step, Hz.
    harmonics : {1, 2}
        2: refine with the cells' second harmonic (:func:`hcdamp.dem.coupling.two_harmonic.refine`).
    maps_2h : sequence of xarray.Dataset, optional
        Two-harmonic maps, one per patch with particles (default:
        :func:`hcdamp.dem.coupling.second_harmonic.load_map`); only with ``harmonics=2``.

    Returns
    -------
    solution : xarray.Dataset
        :func:`harmonic_balance` output, or :func:`hcdamp.dem.coupling.two_harmonic.refine`'s
        (attrs add ``cells_per_patch``, ``particle_mass_per_patch_kg``).
    modes_l1 : xarray.Dataset
        :func:`equivalent_modes` of the scene's excited-mode labels.
    """
    from hcdamp.dem.coupling.maps import load_map
    from hcdamp.dem.coupling.modal import modal_plate, point_rows, sensor_rows

    exc = scene.excitation
    if exc.kind == "random":
        raise InputError("L1 (harmonic balance) needs a sweep or stepped-sine excitation, not random")
    if harmonics not in (1, 2):
        raise InputError(f"L1 harmonics must be 1 or 2, got {harmonics!r}")
    if frequency_hz is None:
        frequency_hz = frequency_lines(exc, resolution_hz)
    patches = [p for p in scene.patches if p.particles_per_cell > 0]
    if maps is None:
        maps = [load_map(p.fill, p.material, scene.contact, kind="one", build=build) for p in patches]
    if len(maps) != len(patches):
        raise InputError(f"{len(patches)} patches with particles need as many maps, got {len(maps)}")
    plate, modes = plate_and_modes if plate_and_modes is not None else modal_plate(scene)
    points = patch_points(patches, n_side)
    phi_p = point_rows(plate, modes, points["x"].values, points["y"].values)[:, 0, :]
    sensors = scene.sensor_table()
    phi_s = sensor_rows(plate, modes, sensors)
    sol = harmonic_balance(modes, phi_p, phi_s, points, maps, frequency_hz, base_accel_g=exc.amplitude_g,
                           bound=bound, sensor_names=list(sensors["channel"].values))
    if harmonics == 2 and patches:
        from hcdamp.dem.coupling import two_harmonic

        if maps_2h is None:
            maps_2h = [load_map(p.fill, p.material, scene.contact, kind="two") for p in patches]
        if len(maps_2h) != len(patches):
            raise InputError(f"{len(patches)} patches with particles need as many two-harmonic maps, got {len(maps_2h)}")
        sol = two_harmonic.refine(sol, modes, phi_p, phi_s, maps, maps_2h, bound=bound, modes_up_to_hz=scene.max_mode_hz)
    sol = sol.assign_coords(response_x=("response", sensors["x"].values), response_y=("response", sensors["y"].values))
    sol.attrs["cells_per_patch"] = [int(p.cells) for p in patches]
    sol.attrs["particle_mass_per_patch_kg"] = [float(points["particle_mass_kg"].values[points["patch"].values == i].sum())
                                               for i in range(len(patches))]
    sol.attrs["points_per_patch"] = int(n_side) ** 2
    sol.attrs["excitation"] = exc.describe()
    modes_l1 = equivalent_modes(modes, phi_p, sol, target_modes(modes, list(scene.excited_damping)))
    return sol, modes_l1
