"""Expand measured modes onto every DOF of a model: EMS, SEREP, static, or ``auto``.

``auto`` uses EMS wherever its diagnostics are healthy (noise gain and pinned-structure
gap within the thresholds of :mod:`expansion.diagnostics`); otherwise SEREP on an
automatically chosen, well-conditioned FE basis with redundancy (at least
``SEREP_REDUNDANCY`` sensors per basis mode); if that basis cannot be found, the
regularised minimum-dynamic-residual expansion (:func:`expansion.serep.mdre`).  Each
mode says which method it got and why.
"""

import numpy as np
import scipy.sparse.linalg as sla
import xarray as xr

from data.errors import InputError
from expansion import diagnostics as dg
from expansion.constraint import eliminate
from expansion.ems import ems
from expansion.femodes import fe_modes
from expansion.measured import align_measured
from expansion.serep import auto_basis, mdre, serep
from expansion.static import static

METHODS = ("auto", "ems", "serep", "static")
SEREP_REDUNDANCY = 2  # sensors per SEREP basis mode (auto basis)
PINNED_BAND = 1.5  # pinned spectrum computed up to this x the highest measured frequency
FE_BAND = 2.0  # FE basis for SEREP / regularised expansion up to this x the highest measured frequency


def check_mass(M):
    """Refuse a mass matrix that is not positive definite (inertia of a symmetric LU)."""
    try:
        lu = sla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    except RuntimeError:
        raise InputError("M is singular: the mass matrix must be positive definite") from None
    if np.array_equal(lu.perm_r, lu.perm_c) and np.any(lu.U.diagonal() <= 0):
        raise InputError("M is not positive definite (it has a non-positive eigenvalue)")


def _serep_block(fe, Phi_s, f, phi_m, C, M, m_total, n_sensors, basis):
    if basis is None:
        idx = auto_basis(fe["frequency"].values, Phi_s, f, dg.MAX_SEREP_CONDITION, max(1, n_sensors // SEREP_REDUNDANCY))
    else:
        idx = [int(j) for j in basis]
        if not idx or min(idx) < 0 or max(idx) >= Phi_s.shape[1]:
            raise InputError(f"SEREP basis indices must be in 0..{Phi_s.shape[1] - 1}, got {idx}")
    Phi = fe["shape"].values[idx]
    shapes, cond, rank = serep(Phi, C, phi_m)
    T = Phi.T @ np.linalg.pinv(Phi_s[:, idx], rcond=1e-3)
    return shapes, cond, len(idx), dg.noise_gain(T, M, m_total), idx


def expand(model, smap, modes, method="auto", noise=0.02, fe=None, serep_basis=None):
    """Expand measured mode shapes onto the model's DOFs, with per-mode diagnostics.

    Parameters
    ----------
    model : data.femodel.FEModel
        M, K over the free DOFs and the DOF table.
    smap : expansion.sensors.SensorMap
        Sensors mapped on the same model.
    modes : xarray.Dataset
        ``frequency(mode)`` (Hz) and ``shape(mode, channel)`` at the sensors (complex allowed).
    method : {"auto", "ems", "serep", "static"}
    noise : float
        Relative sensor noise level for the regularised fallback.
    fe : xarray.Dataset, optional
        FE modes of the model (:func:`expansion.femodes.fe_modes`) covering at least
        2x the highest measured frequency; computed when needed and not given.
    serep_basis : sequence of int, optional
        Indices into `fe` of a chosen SEREP basis (``method="serep"``); automatic by default.

    Returns
    -------
    xarray.Dataset
        ``shape(mode, dof)`` real, in the model's DOF order with its DOF table coords;
        per mode ``frequency`` (Hz), ``method_used``, ``reason``, ``noise_gain``, ``gap``
        (signed relative distance to the nearest coupled pinned frequency),
        ``serep_condition``, ``warning`` ("" when none), ``mpc``; and the pinned spectrum
        ``pinned_frequency(pinned)``, ``pinned_coupled(pinned)``.
    """
    if method not in METHODS:
        raise InputError(f"unknown expansion method {method!r}; choose one of {', '.join(METHODS)}")
    if not 0 < noise < 1:
        raise InputError(f"noise level must be a fraction in (0, 1), got {noise}")
    check_mass(model.M)
    f, phi_m, rows, mpc = align_measured(modes, smap.channels)
    C = smap.C[rows]
    m = C.shape[0]
    elim = eliminate(model.K, model.M, C)
    m_total = dg.total_mass(model)
    pinned = dg.pinned_modes(model, elim, PINNED_BAND * f.max())
    gap = dg.pinned_gap(f, pinned)
    nm = f.size
    out = dict(
        shape=np.zeros((nm, model.K.shape[0])),
        method_used=np.full(nm, method, dtype=object),
        reason=np.full(nm, "requested", dtype=object),
        noise_gain=np.full(nm, np.nan),
        serep_condition=np.full(nm, np.nan),
        warning=np.full(nm, "", dtype=object),
    )
    if method in ("ems", "auto"):
        shapes, transfers = ems(elim, f, phi_m)
        out["shape"][:] = shapes
        out["method_used"][:] = "ems"
        for i, T in enumerate(transfers):
            out["noise_gain"][i] = dg.noise_gain(T, model.M, m_total)
            out["warning"][i] = dg.ems_warning(out["noise_gain"][i], gap[i])
    elif method == "static":
        shapes, T = static(elim, phi_m)
        g = dg.noise_gain(T, model.M, m_total)
        out["shape"][:] = shapes
        out["noise_gain"][:] = g
        out["warning"][:] = [dg.static_warning(fi, pinned, g) for fi in f]
    bad = np.array([bool(w) for w in out["warning"]]) if method == "auto" else np.zeros(nm, bool)
    if method == "serep" or bad.any():
        if fe is None:
            fe = fe_modes(model, fmax_hz=FE_BAND * f.max())
        Phi_s = np.asarray(C @ fe["shape"].values.T)
        sel = np.arange(nm) if method == "serep" else np.flatnonzero(bad)
        shapes, cond, k, g, idx = _serep_block(fe, Phi_s, f, phi_m[sel], C, model.M, m_total, m,
                                             serep_basis if method == "serep" else None)
        sw = dg.serep_warning(cond, k, m)
        labels = ", ".join(f"{fe['frequency'].values[j]:.1f}" for j in idx)
        if method == "serep" or not sw:
            out["shape"][sel] = shapes
            out["method_used"][sel] = "serep"
            out["noise_gain"][sel] = g
            out["serep_condition"][sel] = cond
            for i in sel:
                out["reason"][i] = (
                    "requested" if method == "serep"
                    else f"EMS unhealthy ({out['warning'][i]}); SEREP on {k} FE modes ({labels} Hz), cond {cond:.3g}"
                )
                out["warning"][i] = sw
        else:
            shapes, misfit, maps = mdre(fe["frequency"].values, fe["shape"].values, C, f[sel], phi_m[sel], noise)
            for j, i in enumerate(sel):
                out["shape"][i] = shapes[j]
                out["method_used"][i] = "regularised"
                out["noise_gain"][i] = dg.noise_gain(fe["shape"].values.T @ maps[j], model.M, m_total)
                out["serep_condition"][i] = cond
                out["reason"][i] = (
                    f"EMS unhealthy ({out['warning'][i]}) and no well-conditioned SEREP basis ({sw}); "
                    f"minimum dynamic residual expansion, sensor misfit {100 * misfit[j]:.1f}%"
                )
                out["warning"][i] = ""
    if method == "auto":
        for i in np.flatnonzero(~bad):
            out["reason"][i] = "EMS diagnostics healthy"
    return xr.Dataset(
        {
            "shape": (("mode", "dof"), out["shape"], {"units": "m per m at the sensors (UZ), rad per m (ROTX, ROTY)"}),
            "frequency": ("mode", f, {"units": "Hz"}),
            "method_used": ("mode", out["method_used"].astype(str)),
            "reason": ("mode", out["reason"].astype(str)),
            "noise_gain": ("mode", out["noise_gain"], {"units": "1", "definition": "sigma_max(M^1/2 T)/sqrt(m_total)"}),
            "gap": ("mode", gap, {"units": "1", "definition": "(f_pinned - f)/f, nearest coupled pinned mode"}),
            "serep_condition": ("mode", out["serep_condition"], {"units": "1"}),
            "warning": ("mode", out["warning"].astype(str)),
            "mpc": ("mode", mpc, {"units": "1"}),
            "pinned_frequency": ("pinned", pinned["frequency"].values, {"units": "Hz"}),
            "pinned_coupled": ("pinned", pinned["coupled"].values),
        },
        coords={"mode": np.arange(1, nm + 1), **model.dofs.coords},
        attrs={
            "schema": "expanded_modes",
            "schema_version": 1,
            "method": method,
            "n_sensors": m,
            "interpolation": smap.interpolation,
            "mesh": str(model.meta.get("mesh", "")),
            "n_dofs": model.K.shape[0],
        },
    )
