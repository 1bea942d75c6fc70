"""The report's mode table: test modes by every method beside the paired model modes.

:func:`mode_table` assembles identified modes (one modes dataset per method), the
model's modes and a test-vs-model correlation into one ``xarray.Dataset`` over
``row`` (one row per test mode of the primary method), so the table can be tested,
saved and rendered (HTML, PDF, JSON) from the same numbers.
"""

import numpy as np
import xarray as xr

from hcdamp.data.errors import InputError

#: Preferred primary method: the MDOF fit, then the SDOF ones.
METHOD_ORDER = ("lscf", "circle", "half-power")

#: A mode of another method is the same mode when its frequency is within this fraction.
MATCH_TOLERANCE = 0.03

#: Below this MAC a pairing is flagged.
MAC_WARN = 0.6


def _ci(ds, name, n):
    """Return the ``name_ci`` interval of a modes dataset as an (n, 2) array (NaN if absent)."""
    key = f"{name}_ci"
    if key not in ds:
        return np.full((n, 2), np.nan)
    da = ds[key]
    other = [d for d in da.dims if d != "mode"]
    if len(other) != 1 or da.sizes[other[0]] != 2:
        raise InputError(f"{key} must be over (mode, bound) with two bounds, got dims {da.dims}")
    return np.asarray(da.transpose("mode", other[0]).values, dtype=float)


def _warnings(ds, n):
    """Per-mode warning strings of a modes dataset (``warning`` or ``warnings`` over mode)."""
    for key in ("warning", "warnings"):
        if key in ds and ds[key].dims == ("mode",):
            return [str(w) if w is not None and str(w) not in ("", "nan", "None") else "" for w in ds[key].values]
    return [""] * n


def primary_method(modes):
    """Return the method whose modes anchor the table rows (LSCF when it ran)."""
    for m in METHOD_ORDER:
        if m in modes:
            return m
    if not modes:
        raise InputError("the report needs identified modes from at least one method")
    return next(iter(modes))


def mode_table(modes, model=None, correlation=None, expansion=None, primary=None, tolerance=MATCH_TOLERANCE):
    """Return the mode table as a Dataset over ``row`` and ``method``.

    Parameters
    ----------
    modes : dict of str to xarray.Dataset
        Modes schema per identification method (``frequency(mode)`` Hz,
        ``damping_ratio(mode)``, optional ``*_ci(mode, bound)``, ``warning(mode)``).
    model : xarray.Dataset, optional
        The model's modes (``frequency(mode)`` Hz, optional ``damping_ratio``, coord ``label``).
    correlation : xarray.Dataset, optional
        ``mac(mode, model_mode)`` between the primary method's modes (same order) and
        the model modes; optional ``pair(mode)``: the paired model-mode position, -1
        for none.  Without it, modes are paired by nearest frequency and MAC is NaN.
    expansion : xarray.Dataset, optional
        Expanded modes over ``mode`` (primary method order) with ``method_used`` and
        optional ``warning``.
    primary : str, optional
        Method anchoring the rows (:func:`primary_method` by default).
    tolerance : float
        Relative frequency window for matching other methods' modes to a row.

    Returns
    -------
    xarray.Dataset
        Over ``row``, ``method`` and ``bound`` (lo, hi): ``frequency``, ``frequency_ci``,
        ``damping_ratio``, ``damping_ratio_ci``; over ``row``: ``model_mode`` (1-based,
        0 = unpaired), ``model_label``, ``model_frequency``, ``model_damping_ratio``,
        ``delta_f_percent`` ((test - model)/model of the primary method), ``mac``,
        ``method_used``, ``warning``.
    """
    primary = primary or primary_method(modes)
    if primary not in modes:
        raise InputError(f"primary method {primary!r} has no modes; have {', '.join(modes)}")
    methods = [primary] + [m for m in modes if m != primary]
    anchor = np.asarray(modes[primary]["frequency"].values, dtype=float)
    n = anchor.size
    freq = np.full((n, len(methods)), np.nan)
    zeta = np.full((n, len(methods)), np.nan)
    freq_ci = np.full((n, len(methods), 2), np.nan)
    zeta_ci = np.full((n, len(methods), 2), np.nan)
    notes = [[] for _ in range(n)]
    for j, m in enumerate(methods):
        ds = modes[m]
        f = np.asarray(ds["frequency"].values, dtype=float)
        z = np.asarray(ds["damping_ratio"].values, dtype=float)
        fci, zci = _ci(ds, "frequency", f.size), _ci(ds, "damping_ratio", f.size)
        warn = _warnings(ds, f.size)
        for i, fa in enumerate(anchor):
            if f.size == 0:
                continue
            k = int(np.argmin(np.abs(f - fa)))
            if abs(f[k] - fa) > tolerance * fa:
                continue
            freq[i, j], zeta[i, j] = f[k], z[k]
            freq_ci[i, j], zeta_ci[i, j] = fci[k], zci[k]
            if warn[k]:
                notes[i].append(f"{m}: {warn[k]}")

    model_mode = np.zeros(n, dtype=int)
    mac = np.full(n, np.nan)
    model_f = np.full(n, np.nan)
    model_z = np.full(n, np.nan)
    model_label = [""] * n
    if model is not None and model.sizes.get("mode", 0):
        mf = np.asarray(model["frequency"].values, dtype=float)
        mz = np.asarray(model["damping_ratio"].values, dtype=float) if "damping_ratio" in model else np.full(mf.size, np.nan)
        labels = [str(s) for s in model["label"].values] if "label" in model.coords else [""] * mf.size
        if correlation is not None:
            macm = np.asarray(correlation["mac"].values, dtype=float)
            if macm.shape != (n, mf.size):
                raise InputError(f"correlation MAC is {macm.shape}, expected ({n}, {mf.size}) test x model modes")
            pair = (np.asarray(correlation["pair"].values, dtype=int) if "pair" in correlation
                    else np.argmax(macm, axis=1))
        else:
            macm = None
            pair = np.argmin(np.abs(anchor[:, None] - mf[None, :]), axis=1)
        for i in range(n):
            p = int(pair[i])
            if p < 0:
                notes[i].append("no model mode paired")
                continue
            model_mode[i] = p + 1
            model_f[i], model_z[i], model_label[i] = mf[p], mz[p], labels[p]
            if macm is None:
                notes[i].append("paired by frequency (no shapes)")
            else:
                mac[i] = macm[i, p]
                if mac[i] < MAC_WARN:
                    notes[i].append(f"MAC {mac[i]:.2f} < {MAC_WARN}")
    method_used = [""] * n
    if expansion is not None:
        if expansion.sizes.get("mode") != n:
            raise InputError(f"expansion has {expansion.sizes.get('mode')} modes, the primary method {n}")
        if "method_used" in expansion:
            method_used = [str(v) for v in expansion["method_used"].values]
        for i, w in enumerate(_warnings(expansion, n)):
            if w:
                notes[i].append(f"expansion: {w}")

    return xr.Dataset(
        {
            "frequency": (("row", "method"), freq, {"units": "Hz"}),
            "frequency_ci": (("row", "method", "bound"), freq_ci, {"units": "Hz"}),
            "damping_ratio": (("row", "method"), zeta, {"units": "1"}),
            "damping_ratio_ci": (("row", "method", "bound"), zeta_ci, {"units": "1"}),
            "model_mode": ("row", model_mode),
            "model_label": ("row", model_label),
            "model_frequency": ("row", model_f, {"units": "Hz"}),
            "model_damping_ratio": ("row", model_z, {"units": "1"}),
            "delta_f_percent": ("row", 100 * (anchor - model_f) / model_f, {"units": "%"}),
            "mac": ("row", mac, {"units": "1"}),
            "method_used": ("row", method_used),
            "warning": ("row", ["; ".join(w) for w in notes]),
        },
        coords={"row": np.arange(1, n + 1), "method": methods, "bound": ["lo", "hi"]},
        attrs={"primary_method": primary, "match_tolerance": tolerance},
    )


def _fmt(value, ci, scale, digits):
    if not np.isfinite(value):
        return "–"
    text = f"{value * scale:.{digits}f}"
    if np.all(np.isfinite(ci)):
        text += f" [{ci[0] * scale:.{digits}f}, {ci[1] * scale:.{digits}f}]"
    return text


def format_likeforlike(table):
    """The like-for-like table (:func:`hcdamp.validation.likeforlike.compare`) as ``(headers, rows)``.

    Per mode: damping in percent by estimator for test and model (a failed estimate is
    "failed", its reason in the last column), the spread of each side, the peak
    transmissibilities at the model's strongest sensor and the peak-equivalent damping.  A side
    without a spread (fewer than two estimates) says why in the last column.
    """
    est = [str(e) for e in table["estimator"].values]
    headers = ["mode", "f test (Hz)", "f model (Hz)"]
    headers += [f"ζ test {e} (%)" for e in est if e != "linearised"] + ["spread test (%)"]
    headers += [f"ζ model {e} (%)" for e in est] + ["spread model (%)"]
    headers += ["sensor", "T test", "T model", "T bare", "ζ_eq test (%)", "ζ_eq model (%)", "failed"]
    rows = []
    nan2 = (np.nan, np.nan)
    for k in range(table.sizes["mode"]):
        r = table.isel(mode=k)
        cells = [(str(r["label"].item()), str(r["label"].item()))]
        for side in ("test", "model"):
            v = float(r["frequency"].sel(side=side))
            cells.append((_fmt(v, nan2, 1, 1), v))
        why = []
        for side in ("test", "model"):
            for e in est:
                if side == "test" and e == "linearised":
                    continue
                z = float(r["damping_ratio"].sel(side=side, estimator=e))
                reason = str(r["reason"].sel(side=side, estimator=e).item())
                if not np.isfinite(z) and reason:
                    why.append(f"{side} {e}: {reason}")
                cells.append(("failed" if not np.isfinite(z) else _fmt(z, nan2, 100, 2), z))
            sp, rel = float(r["identification_spread"].sel(side=side)), float(r["identification_spread_relative"].sel(side=side))
            cells.append((_fmt(sp, nan2, 100, 2) + (f" ({100 * rel:.0f}%)" if np.isfinite(rel) else ""), sp))
            if not np.isfinite(sp) and "spread_reason" in r:  # no identification uncertainty: say why
                why.append(f"{side} spread: {r['spread_reason'].sel(side=side).item()}")
        cells.append((str(r["sensor"].item()), str(r["sensor"].item())))
        for v in (float(r["peak_T"].sel(side="test")), float(r["peak_T"].sel(side="model")), float(r["peak_T_bare"])):
            cells.append((_fmt(v, nan2, 1, 2), v))
        for side in ("test", "model"):
            v = float(r["zeta_peak_equivalent"].sel(side=side))
            cells.append((_fmt(v, nan2, 100, 2), v))
        cells.append(("; ".join(why), "; ".join(why)))
        rows.append(cells)
    return headers, rows


def calibration_table(table, predicted, cal):
    """Damping per excited mode: test, a-priori model and calibrated model (with interval).

    Parameters
    ----------
    table : xarray.Dataset
        :func:`mode_table` (test damping of the primary method, paired model mode and its
        a-priori damping).
    predicted : dict
        :func:`hcdamp.validation.calibration.run.predict` output, by mode label.
    cal : dict
        The calibration (CAL.json).

    Returns
    -------
    xarray.Dataset
        Over ``row`` (one per calibrated mode): ``label``, ``test``, ``a_priori``,
        ``calibrated``, ``calibrated_lo``, ``calibrated_hi`` (damping ratios; a-priori and
        calibrated by the calibration's estimator, like with like); attrs
        ``kind = "calibration"`` and ``calibrated_on`` (which parameters, on what).
    """
    primary = table.attrs["primary_method"]
    labels = [str(v) for v in table["model_label"].values]
    rows = {k: [] for k in ("label", "test", "a_priori", "calibrated", "calibrated_lo", "calibrated_hi")}
    for label, p in predicted.items():
        i = labels.index(label) if label in labels else None
        rows["label"].append(label)
        rows["test"].append(float(table["damping_ratio"].sel({"method": primary}).values[i]) if i is not None else np.nan)
        prior = p.get("damping_ratio_a_priori")  # the uncalibrated model by the calibration's estimator
        rows["a_priori"].append(np.nan if prior is None else prior)
        ci = p["damping_ratio_interval"] or (np.nan, np.nan)
        rows["calibrated"].append(np.nan if p["damping_ratio"] is None else p["damping_ratio"])
        rows["calibrated_lo"].append(ci[0])
        rows["calibrated_hi"].append(ci[1])
    on = cal["calibrated_on"]
    pars = "; ".join(f"{q['name']} = {q['median']:.3g} [{q['interval_90'][0]:.3g}, {q['interval_90'][1]:.3g}]"
                     for q in cal["parameters"])
    text = (f"Calibrated {pars} (posterior median [90%]) on {on['source']}: {on['n_values']} damping ratios "
            f"at fills {', '.join(f'{f:g}' for f in on['fills'])}, {', '.join(f'{a:g}' for a in on['amplitudes_g'])} g, "
            f"{on['frequency_hz'][0]:.0f}-{on['frequency_hz'][1]:.0f} Hz; chosen by leave-one-configuration-out "
            f"cross-validation; estimator {cal['forward_model']['estimator']}. Calibrated: posterior-predictive "
            f"median [90% interval, scatter included]; test: the {primary} estimate.")
    nested = cal.get("selection_cv")
    if nested:
        text += (f" Held-out error of the whole procedure (each configuration left out, the parameters chosen and "
                 f"fitted without it): mean {nested['mean_abs_error']:.1%}, worst configuration "
                 f"{nested['worst_fold_mean_abs_error']:.1%}, 90% intervals covering {nested['coverage_90']:.0%}.")
    return xr.Dataset({k: ("row", v) for k, v in rows.items()}, coords={"row": np.arange(1, len(rows["label"]) + 1)},
                      attrs={"kind": "calibration", "calibrated_on": text})


def _format_calibration(table):
    headers = ["mode", "ζ test (%)", "ζ a-priori (%)", "ζ calibrated (%) [90%]"]
    rows = []
    for i in range(table.sizes["row"]):
        r = table.isel(row=i)
        z = float(r["calibrated"])
        rows.append([(str(r["label"].item()), str(r["label"].item())),
                     (_fmt(float(r["test"]), (np.nan, np.nan), 100, 2), float(r["test"])),
                     (_fmt(float(r["a_priori"]), (np.nan, np.nan), 100, 2), float(r["a_priori"])),
                     (_fmt(z, (float(r["calibrated_lo"]), float(r["calibrated_hi"])), 100, 2), z)])
    return headers, rows


def format_table(table):
    """Return the mode table as text for rendering: ``(headers, rows)``.

    Each row is a list of ``(text, sort_key)`` cells; ``sort_key`` is a float (NaN
    sorts last) or the text itself.  Damping ratios are shown in percent.  The
    like-for-like table and a :func:`calibration_table` (attrs ``kind``) have their own
    layouts (:func:`format_likeforlike`, four columns).
    """
    if table.attrs.get("kind") == "likeforlike":
        return format_likeforlike(table)
    if table.attrs.get("kind") == "calibration":
        return _format_calibration(table)
    methods = [str(m) for m in table["method"].values]
    headers = ["#"]
    for m in methods:
        headers += [f"f {m} (Hz)", f"ζ {m} (%)"]
    headers += ["model", "f model (Hz)", "ζ model (%)", "Δf (%)", "MAC", "expansion", "warnings"]
    rows = []
    for i in range(table.sizes["row"]):
        r = table.isel(row=i)
        cells = [(str(int(r["row"])), float(r["row"]))]
        for m in methods:
            f, z = float(r["frequency"].sel({"method": m})), float(r["damping_ratio"].sel({"method": m}))
            cells.append((_fmt(f, r["frequency_ci"].sel({"method": m}).values, 1, 1), f))
            failed = np.isfinite(f) and not np.isfinite(z)  # matched mode, no damping: the reason is in warnings
            cells.append(("failed (see warnings)" if failed else
                          _fmt(z, r["damping_ratio_ci"].sel({"method": m}).values, 100, 2), z))
        mm = int(r["model_mode"])
        label = str(r["model_label"].item())
        cells.append(((f"{mm} {label}".strip() if mm else "–"), float(mm) if mm else np.nan))
        for key, scale, digits in (("model_frequency", 1, 1), ("model_damping_ratio", 100, 2),
                                   ("delta_f_percent", 1, 2), ("mac", 1, 3)):
            v = float(r[key])
            cells.append((_fmt(v, (np.nan, np.nan), scale, digits), v))
        cells.append((str(r["method_used"].item()) or "–", str(r["method_used"].item())))
        cells.append((str(r["warning"].item()), str(r["warning"].item())))
        rows.append(cells)
    return headers, rows
