"""Expand measured modes onto every DOF of a model: EMS, SEREP, static, or ``auto``.

``auto`` uses EMS wherever its diagnostics are healthy (noise gain and pinned-structure
gap within the thresholds of :mod:`hcdamp.expansion.diagnostics`); otherwise SEREP on a basis of
its own: the FE mode the measured mode pairs with (:func:`hcdamp.expansion.aliasing.identify`)
first, then the FE modes nearest in frequency that keep the basis well-conditioned, free of
modes alike at the sensors (spatial aliasing), with redundancy (at least
``SEREP_REDUNDANCY`` sensors per basis mode); if that basis cannot be found, the
regularised minimum-dynamic-residual expansion (:func:`hcdamp.expansion.serep.mdre`).  SEREP is
refused where an aliased partner of the paired FE mode lies near the measured frequency
(the sensors and the frequency cannot tell which was measured), and a SEREP or regularised
result that resembles another FE mode more than the paired one is rejected: the mode then
keeps its EMS shape with EMS's warning and the reason.  Each mode says which method it got
and why.
"""

import numpy as np
import scipy.sparse.linalg as sla
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.expansion import diagnostics as dg
from hcdamp.expansion.constraint import eliminate
from hcdamp.expansion.ems import ems
from hcdamp.expansion.femodes import fe_modes
from hcdamp.expansion.measured import align_measured
from hcdamp.expansion.aliasing import basis_aliasing, identify, shape_check
from hcdamp.expansion.serep import auto_basis, mdre, serep
from hcdamp.expansion.static import static

#: Expansion methods of :func:`expand` ("auto" chooses per mode and says why).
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


def _serep_mode(fe, Phi_s, f, pm, C, M, m_total, basis, ident, i):
    """SEREP of one measured mode on its own basis: the paired FE mode first, aliased partners excluded.

    Returns (shape, condition, basis indices, noise gain, warning sentences).
    """
    m = C.shape[0]
    fe_f = fe["frequency"].values
    j = int(ident["paired"][i])
    if basis is None:
        idx = auto_basis(fe_f, Phi_s, [f], dg.MAX_SEREP_CONDITION, max(1, m // SEREP_REDUNDANCY),
                         first=j if j >= 0 else None, exclude=ident["aliased"][i], max_auto_mac=dg.MAX_SENSOR_AUTOMAC)
    else:
        idx = [int(k) for k in basis]
        if not idx or min(idx) < 0 or max(idx) >= Phi_s.shape[1]:
            raise InputError(f"SEREP basis indices must be in 0..{Phi_s.shape[1] - 1}, got {idx}")
    Phi = fe["shape"].values[idx]
    shapes, cond, _ = serep(Phi, C, pm[None])
    T = Phi.T @ np.linalg.pinv(Phi_s[:, idx], rcond=1e-3)
    a_mac, (ka, kb) = basis_aliasing(Phi_s[:, idx])
    issues = [dg.aliasing_warning(f, ident["alias_mac"][i], fe_f[max(ident["partner"][i], 0)], ident["ambiguous"][i]),
              dg.basis_aliasing_warning(a_mac, fe_f[idx[ka]], fe_f[idx[kb]])]
    return shapes[0], cond, idx, dg.noise_gain(T, M, m_total), issues


def _shape_issue(shape, fe, M, j):
    """dg.shape_warning of an expanded shape against the paired FE mode `j`; also returns the paired MAC."""
    fe_f = fe["frequency"].values
    paired_mac, best, best_mac = shape_check(shape, fe["shape"].values, M, j)
    return dg.shape_warning(paired_mac, fe_f[j] if j >= 0 else np.nan, fe_f[best], best_mac), paired_mac


def _sentence(kind, issues):
    issues = [w for w in issues if w]
    return f"{kind} cannot be trusted: " + "; ".join(issues) + "." if issues else ""


def _serep_or_fallback(out, alias, i, method, model, C, fe, Phi_s, f, phi_m, noise, m_total, ident, basis):
    """Expand mode `i` by SEREP (forced, or auto where EMS is unhealthy) and check the result.

    auto: an ambiguous pairing refuses SEREP; an ill-conditioned basis gives the regularised
    expansion; a result that is not its paired FE mode is rejected.  A refused or rejected
    mode keeps its (warned) EMS shape and the warning says why SEREP was not used.
    """
    m, M, fe_f = C.shape[0], model.M, fe["frequency"].values
    j = int(ident["paired"][i])
    shape, cond, idx, g, issues = _serep_mode(fe, Phi_s, f[i], phi_m[i], C, M, m_total, basis, ident, i)
    sw = dg.serep_warning(cond, len(idx), m)
    labels = ", ".join(f"{fe_f[k]:.1f}" for k in idx)
    ems_warning = out["warning"][i]
    if method == "serep":
        shape_issue, alias["paired_mac"][i] = _shape_issue(shape, fe, M, j)
        out["shape"][i], out["noise_gain"][i], out["serep_condition"][i] = shape, g, cond
        out["warning"][i] = _sentence("SEREP", [sw.removeprefix("SEREP cannot be trusted: ").rstrip(".")] + issues
                                      + [shape_issue])
        return
    refused = _sentence("SEREP", issues[:1])
    if not refused and not sw:
        shape_issue, pmac = _shape_issue(shape, fe, M, j)
        if not shape_issue:
            out["shape"][i], out["noise_gain"][i], out["serep_condition"][i] = shape, g, cond
            out["method_used"][i], alias["paired_mac"][i], out["warning"][i] = "serep", pmac, ""
            out["reason"][i] = f"EMS unhealthy ({ems_warning}); SEREP on {len(idx)} FE modes ({labels} Hz), cond {cond:.3g}"
            return
        refused = f"the SEREP result on {len(idx)} FE modes ({labels} Hz) was rejected: {shape_issue}."
    elif not refused:
        shapes, misfit, maps = mdre(fe_f, fe["shape"].values, C, f[i:i + 1], phi_m[i:i + 1], noise)
        shape_issue, pmac = _shape_issue(shapes[0], fe, M, j)
        if not shape_issue:
            out["shape"][i], out["method_used"][i], out["warning"][i] = shapes[0], "regularised", ""
            out["noise_gain"][i] = dg.noise_gain(fe["shape"].values.T @ maps[0], M, m_total)
            out["serep_condition"][i], alias["paired_mac"][i] = cond, pmac
            out["reason"][i] = (f"EMS unhealthy ({ems_warning}) and no well-conditioned SEREP basis ({sw}); "
                                f"minimum dynamic residual expansion, sensor misfit {100 * misfit[0]:.1f}%")
            return
        refused = f"no well-conditioned SEREP basis ({sw}) and the regularised result was rejected: {shape_issue}."
    out["reason"][i] = f"EMS unhealthy and SEREP not usable ({refused}); the EMS shape is kept, with its warning"
    out["warning"][i] = f"{ems_warning} {refused}"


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
        FE modes of the model (:func:`hcdamp.expansion.femodes.fe_modes`) covering at least
        2x the highest measured frequency; computed when needed and not given.
    serep_basis : sequence of int, optional
        Indices into `fe` of a chosen SEREP basis (``method="serep"``); automatic by default.

    Returns
    -------
    xarray.Dataset
        ``shape(mode, dof)`` real, in the model's DOF order with its DOF table coords;
        per mode ``frequency`` (Hz), ``method_used``, ``reason``, ``noise_gain``, ``gap``
        (signed relative distance to the nearest coupled pinned frequency),
        ``serep_condition``, ``warning`` ("" when none), ``mpc``; where FE modes were used
        (SEREP forced or considered), else NaN: ``paired_fe_frequency`` (Hz), ``alias_mac`` and
        ``alias_partner_frequency`` (Hz) of :func:`hcdamp.expansion.aliasing.identify`, ``paired_mac``
        (full-field MAC of a SEREP or regularised result with the paired FE mode); and the
        pinned spectrum ``pinned_frequency(pinned)``, ``pinned_coupled(pinned)``.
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
    alias = dict(alias_mac=np.full(nm, np.nan), alias_partner=np.full(nm, np.nan), paired_fe=np.full(nm, np.nan),
                 paired_mac=np.full(nm, np.nan))
    if method == "serep" or bad.any():
        if fe is None:
            fe = fe_modes(model, fmax_hz=FE_BAND * f.max())
        fe_f = fe["frequency"].values
        Phi_s = np.asarray(C @ fe["shape"].values.T)
        ident = identify(fe_f, Phi_s, f, phi_m, dg.MAX_SENSOR_AUTOMAC)
        ok = ident["paired"] >= 0
        alias["paired_fe"][ok] = fe_f[ident["paired"][ok]]
        alias["alias_mac"] = ident["alias_mac"]
        alias["alias_partner"][ok] = fe_f[ident["partner"][ok]]
        for i in (np.arange(nm) if method == "serep" else np.flatnonzero(bad)):
            _serep_or_fallback(out, alias, i, method, model, C, fe, Phi_s, f, phi_m, noise, m_total, ident,
                               serep_basis if method == "serep" else None)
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
            "paired_fe_frequency": ("mode", alias["paired_fe"], {"units": "Hz", "long_name": "FE mode paired with the "
                                    "measured mode (sensor MAC within the pairing window); NaN when not computed"}),
            "alias_mac": ("mode", alias["alias_mac"], {"units": "1", "long_name": "largest sensor auto-MAC of the paired "
                          "FE mode with another FE mode"}),
            "alias_partner_frequency": ("mode", alias["alias_partner"], {"units": "Hz"}),
            "paired_mac": ("mode", alias["paired_mac"], {"units": "1", "long_name": "full-field MAC of the SEREP or "
                           "regularised result with the paired FE mode"}),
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
