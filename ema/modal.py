"""Modal identification from an FRF dataset: one entry point, three methods, honest warnings.

``identify(frf, method, band)`` returns the modes schema (:mod:`ema.modes`).

* ``"lscf"``: poly-reference LSCF poles for every order (:mod:`ema.lscf`), stabilization
  diagram and automatic selection (:mod:`ema.stabilization`), then LSFD with residual
  terms and a variable-projection refinement of the poles (:func:`ema.lsfd.refine`).
  Confidence intervals: the refinement's Gauss–Newton covariance (inflated by the
  measured line-to-line correlation of the residual), ±1.96σ.
* ``"half-power"`` and ``"circle"``: peaks of the mode indicator (:mod:`ema.peaks`), then
  for each mode an SDOF estimate on the FRF with every other mode and the residual terms
  subtracted by LSFD, iterated to a fixed point (:mod:`ema.halfpower`,
  :mod:`ema.circlefit`); channels where the mode is strong are combined, weighted by
  |A|².  Confidence intervals: block wild residual bootstrap (the LSFD residual, times a
  random unit phase per block of 4 lines, replaces the data's noise; the estimator re-run on each replica),
  estimate ± 1.96 bootstrap standard deviations.
  Both capture noise, not systematic error.  A bootstrap over Welch segments
  (``ema.frf.estimate_frf(keep_segments=True)``) is not used: with a sine sweep each line
  is excited by only ~3 of the ~150 segments, so ~5% of resampled replicas leave a line
  unexcited (Poisson(3) = 0) and its FRF undefined.

The window's resolution bias (:mod:`ema.resolution`) is removed from the data for LSCF
and the circle fit, and by the bandwidth formula for half-power.  Every mode carries a
``warning`` when the method is outside its range: resolution Δf > ζf/2, modes closer
than their bandwidths, a poor model fit or low coherence at the resonance (clipping,
nonlinearity), or a wide confidence interval.
"""

import functools

import numpy as np
from threadpoolctl import threadpool_limits

from data.errors import InputError
from ema import circlefit, halfpower, lscf, lsfd, peaks, resolution, stabilization
from ema.modes import make_modes

METHODS = ("lscf", "half-power", "circle")
#: Largest Δf/(ζf) each method accepts without a warning: DESIGN's ζf/2 for half-power (its
#: bias formula holds there); the sharpened data of LSCF and the circle fit keep an
#: O((Δf/ζf)⁴) residual bias that reaches ~1% at 0.42 (measured), hence ζf/3.
RESOLUTION = {"half-power": 1 / 2, "circle": 1 / 3, "lscf": 1 / 3}
#: Channels whose modal constant is at least this fraction of the largest take part in SDOF estimates.
STRONG = 0.3
#: Relative model misfit near a resonance above which a mode is flagged.
MISFIT = 0.03
#: Coherence at the resonance below which a mode is flagged.
COHERENCE = 0.9
#: Relative width of the damping interval above which a mode is flagged.
CI_WIDTH = 0.2
#: Factor on the stability tolerances (frequency, damping, cluster gap) of the LSCF fallback selection.
LOOSE_FACTOR = 4.0
#: Shape MAC a pole needs against the previous order in the fallback selection.
LOOSE_MAC = 0.8
#: Largest damping ratio a pole may have in the fallback selection.
LOOSE_MAX_DAMPING = 0.3
#: Lines sharing one random phase in the wild bootstrap (Welch noise is correlated over ~3 lines).
BOOTSTRAP_BLOCK = 4
_Z95 = 1.959964


def _prepare(frf, band):
    """Validated FRF values in the band: (values (F, O, I), frequency, dofs, coherence, σ²)."""
    if "frf" not in frf:
        raise InputError("the FRF dataset has no 'frf' variable (FRF schema of DESIGN.md)")
    da = frf["frf"]
    if set(da.dims) != {"frequency", "response", "reference"}:
        raise InputError(f"frf must have dims (frequency, response, reference), got {da.dims}")
    da = da.transpose("frequency", "response", "reference")
    f = np.asarray(da["frequency"].values, dtype=float)
    if f.size < 3 or np.any(np.diff(f) <= 0):
        raise InputError("FRF frequencies must be increasing, with at least three lines")
    lo, hi = (f[0], f[-1]) if band is None else (float(band[0]), float(band[1]))
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise InputError(f"band must be FMIN < FMAX, got {lo} {hi}")
    if lo < f[0] - 1e-9 or hi > f[-1] + 1e-9:
        raise InputError(f"band {lo:g}-{hi:g} Hz is outside the FRF's {f[0]:g}-{f[-1]:g} Hz")
    sel = (f >= lo) & (f <= hi)
    if sel.sum() < 20:
        raise InputError(f"band {lo:g}-{hi:g} Hz holds only {int(sel.sum())} lines; need at least 20")
    values = np.asarray(da.values[sel], dtype=complex)
    if not np.all(np.isfinite(values)):
        bad = da["response"].values[~np.isfinite(values).all(axis=(0, 2))]
        raise InputError(f"FRF has NaN or infinite values for response(s) {', '.join(map(str, bad))}")
    names = [str(c) for c in da["response"].values]
    dofs = {"channel": names}
    for key in ("x", "y", "direction"):
        if key in da.coords and da.coords[key].dims == ("response",):
            dofs[key] = da.coords[key].values
    coh = None
    if "coherence" in frf:
        c = frf["coherence"]
        c = c if "reference" in c.dims else c.expand_dims("reference", axis=-1)
        coh = np.asarray(c.transpose("frequency", "response", "reference").values[sel], dtype=float)
    variance = resolution.frf_kernel_variance(frf)
    background = 1.0 if str(frf.attrs.get("units", "")) == "g/g" else None
    return values, f[sel], dofs, coh, variance, background


@threadpool_limits.wrap(limits=1, user_api="blas")  # small dense problems: threads only cost here
def identify(frf, method="lscf", band=None, *, max_order=60, n_bootstrap=40, seed=0):
    """Identify natural frequencies, damping ratios and shapes from an FRF dataset.

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema: ``frf(frequency, response, reference)`` complex, optional ``coherence``,
        attrs ``window``, ``nperseg``, ``fs`` (for the resolution correction), ``units``.
    method : {"lscf", "half-power", "circle"}
    band : (float, float), optional
        Frequency band (Hz); default the whole FRF.
    max_order : int
        Highest LSCF denominator order of the stabilization diagram.
    n_bootstrap : int
        Bootstrap replicas for the SDOF methods' intervals.
    seed : int
        Bootstrap seed.

    Returns
    -------
    xarray.Dataset
        The modes schema (:mod:`ema.modes`), shapes = modal constants A (φΓ for a
        transmissibility) of the first reference, sorted by frequency.
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    values, f, dofs, coh, variance, background = _prepare(frf, band)
    notes = []
    if variance is None:
        notes.append("the window's resolution bias is not corrected (window, nperseg or fs unknown, or a window "
                     "with end jumps)")
    corrected = values if variance is None else resolution.sharpen(values, f, variance)
    if method == "lscf":
        res = _lscf(corrected, f, max_order)
    else:
        if method == "half-power":
            est = functools.partial(halfpower.estimate, variance=variance or 0.0)
            data = values
        else:
            est, data = circlefit.estimate, corrected
        res = _sdof(data, corrected, f, est, background, n_bootstrap, seed)
    fn, zeta = res["frequency"], res["damping_ratio"]
    const, _, model = lsfd.fit(corrected, f, fn, zeta)
    warn = _checks(method, corrected, model, const, f, fn, zeta, res["damping_ratio_ci"], coh, dofs, res["reasons"])
    warn = ["; ".join(notes + w) for w in warn]
    shape = const[:, :, np.argmax(np.sum(np.abs(const) ** 2, axis=(0, 1)))]
    return make_modes(fn, zeta, res["frequency_ci"], res["damping_ratio_ci"], shape, dofs, warn, method,
                      band=[float(f[0]), float(f[-1])], max_order=max_order if method == "lscf" else None,
                      n_bootstrap=n_bootstrap if method != "lscf" else None,
                      resolution_correction=variance is not None,
                      ci=res["ci"])


def stabilization_diagram(frf, band=None, max_order=60):
    """LSCF stabilization diagram of an FRF dataset: the poles ``identify(method="lscf")`` selects from.

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema (as for :func:`identify`); the window's resolution bias is removed first when known.
    band : (float, float), optional
        Frequency band (Hz); default the whole FRF.
    max_order : int
        Highest LSCF denominator order (lowered to what the band's lines support).

    Returns
    -------
    xarray.Dataset
        :func:`ema.stabilization.diagram` output, over ``pole``.
    """
    values, f, _, _, variance, _ = _prepare(frf, band)
    corrected = values if variance is None else resolution.sharpen(values, f, variance)
    return stabilization.diagram(_poles(corrected, f, max_order), (f[0], f[-1]))


def _poles(values, f, max_order):
    """LSCF poles of every order up to `max_order`, lowered to what the lines support."""
    order = int(min(max_order, values.shape[0] * values.shape[1] // (values.shape[1] + values.shape[2]) - 2))
    return lscf.poles_all_orders(values, f, order)


def _lscf(values, f, max_order):
    """LSCF + stabilization + automatic selection + refined poles with covariance intervals.

    When no pole meets the stability criteria (a heavily damped mode in a band not much wider
    than its bandwidth, or a nonlinear one, scatters the poles of successive orders), the
    criteria are loosened by :data:`LOOSE_FACTOR`, the best-clustered poles serve as the start
    of the variable-projection refinement (which converges from a rough start), with a warning.
    """
    orders = _poles(values, f, max_order)
    diag = stabilization.diagram(orders, (f[0], f[-1]))
    sel = stabilization.select(diag)
    fallback = []
    if sel.sizes["mode"] == 0:
        loose = {k: LOOSE_FACTOR * diag.attrs[k] for k in ("tol_frequency", "tol_damping")}
        diag = stabilization.diagram(orders, (f[0], f[-1]), tol_mac=LOOSE_MAC, max_damping=LOOSE_MAX_DAMPING, **loose)
        sel = stabilization.select(diag, min_fraction=0.1, tol_cluster=LOOSE_FACTOR * 0.005)
        if sel.sizes["mode"] == 0:
            raise InputError(f"no stable poles in {f[0]:g}-{f[-1]:g} Hz up to order {orders[-1]['order'] if orders else 0}; "
                             "check the band holds a resonance and the FRF is not noise")
        fallback = [f"no pole met the stability criteria (heavy damping, a band narrower than the mode, or "
                    f"nonlinearity?); the best-clustered pole under {LOOSE_FACTOR:g}x looser criteria ({int(c)} "
                    "orders) was refined by LSFD" for c in sel["count"].values]
    fn0, z0 = sel["frequency"].values, sel["damping_ratio"].values
    ref = lsfd.refine(values, f, fn0, z0)
    fn, zeta = ref["frequency"], ref["damping_ratio"]
    reasons = [[w] for w in fallback] if fallback else [[] for _ in fn]
    if fallback:  # the loosened pole is only a start: trust the refinement wherever it stays in the band
        bad = (not ref["success"]) | (fn <= f[0]) | (fn >= f[-1]) | ~(zeta < LOOSE_MAX_DAMPING)
    else:
        bad = (not ref["success"]) | (np.abs(fn / fn0 - 1) > 0.01) | (np.abs(np.log(zeta / z0)) > 0.3)
    for i in np.flatnonzero(np.atleast_1d(bad)):
        reasons[i].append("the pole refinement moved far from the LSCF pole; the LSCF pole is reported")
    fn = np.where(bad, fn0, fn)
    zeta = np.where(bad, z0, zeta)
    fs = np.where(bad, sel["frequency_spread"].values, ref["frequency_std"])
    zs = np.where(bad, sel["damping_spread"].values, ref["damping_ratio_std"])
    return {
        "frequency": fn, "damping_ratio": zeta, "reasons": reasons,
        "frequency_ci": np.stack([fn - _Z95 * fs, fn + _Z95 * fs], axis=1),
        "damping_ratio_ci": np.stack([zeta - _Z95 * zs, zeta + _Z95 * zs], axis=1),
        "ci": "Gauss-Newton covariance of the variable-projection refinement (noise only), 95%",
    }


def _sdof_pass(values, f, fn, zeta, estimator):
    """One pass of isolate-and-estimate over all modes; returns new (fn, zeta, reasons)."""
    cols = values.reshape(values.shape[0], -1)
    new_f, new_z, reasons = fn.copy(), zeta.copy(), []
    isolated, const = lsfd.isolate(cols, f, fn, zeta)
    for r in range(fn.size):
        iso = isolated[r]
        amp = np.abs(const[r])
        strong = np.flatnonzero(amp >= STRONG * amp.max())
        ef, ez, why = estimator(iso[:, strong], f, fn[r], zeta[r])
        ok = np.isfinite(ez)
        if ok.any():
            w = amp[strong][ok] ** 2
            new_f[r] = np.sum(w * ef[ok]) / w.sum()
            new_z[r] = np.sum(w * ez[ok]) / w.sum()
        else:
            new_f[r], new_z[r] = np.nan, np.nan
        reasons.append(list(why))
    return new_f, new_z, reasons


def _sdof(values, corrected, f, estimator, background, n_bootstrap, seed, iterations=8):
    """Peak picking, then SDOF estimates with neighbour compensation iterated, then bootstrap.

    The bootstrap noise e is the residual of the LSFD fit to the resolution-corrected FRF
    (noise, not window bias); replicas are ``values − e + e·v`` with random unit phases v.
    """
    idx = peaks.pick(values, f, background=background)
    if idx.size == 0:
        raise InputError(f"no resonance peak in {f[0]:g}-{f[-1]:g} Hz")
    fn = f[idx].astype(float)
    zeta = np.full(fn.size, 0.01)
    cols = values.reshape(values.shape[0], -1)
    for r, k in enumerate(idx):  # start: naive half-power on the strongest column, no compensation
        c = np.argmax(np.abs(cols[k]))
        z = halfpower.estimate(cols[:, c] - (background or 0.0), f, fn[r], 0.01)[1][0]
        zeta[r] = z if np.isfinite(z) and 0 < z < 0.3 else 0.01
    ever = np.zeros(fn.size, bool)
    for _ in range(iterations):
        new_f, new_z, reasons = _sdof_pass(values, f, fn, zeta, estimator)
        failed = ~np.isfinite(new_z)
        ever |= ~failed
        new_f[failed], new_z[failed] = fn[failed], zeta[failed]
        done = np.all(np.abs(new_f / fn - 1) < 1e-7) and np.all(np.abs(new_z / zeta - 1) < 1e-5)
        fn, zeta = new_f, new_z
        if done:
            break
    for r in np.flatnonzero(failed):
        reasons[r].append("the estimate did not converge; the last iterate is reported" if ever[r] else
                          "the estimate failed in every iteration; the damping ratio reported is only the "
                          f"starting guess {zeta[r]:.3g} (use LSCF or a wider band)")
    corr = corrected.reshape(cols.shape)
    resid = corr - lsfd.fit(corr, f, fn, zeta)[2]
    rng = np.random.default_rng(seed)
    n_block = -(-resid.shape[0] // BOOTSTRAP_BLOCK)
    boot = []
    for _ in range(n_bootstrap):
        # one random phase per block of lines keeps the noise's line-to-line correlation
        phase = np.repeat(np.exp(2j * np.pi * rng.random((n_block, resid.shape[1]))), BOOTSTRAP_BLOCK,
                          axis=0)[: resid.shape[0]]
        bf, bz, _ = _sdof_pass(cols + resid * (phase - 1), f, fn, zeta, estimator)
        boot.append((bf, bz))
    boot = np.array(boot).reshape(n_bootstrap, 2, fn.size)  # (B, 2, R)
    with np.errstate(invalid="ignore"):
        sd = np.nanstd(boot, axis=0, ddof=1) if n_bootstrap > 1 else np.full((2, fn.size), np.nan)
    return {
        "frequency": fn, "damping_ratio": zeta, "reasons": reasons,
        "frequency_ci": np.stack([fn - _Z95 * sd[0], fn + _Z95 * sd[0]], axis=1),
        "damping_ratio_ci": np.stack([zeta - _Z95 * sd[1], zeta + _Z95 * sd[1]], axis=1),
        "ci": f"wild residual bootstrap, {n_bootstrap} replicas, estimate +- 1.96 sd (noise only), 95%",
    }


def _checks(method, values, model, const, f, fn, zeta, zeta_ci, coh, dofs, reasons):
    """Per-mode warning sentences (see module docstring)."""
    df = f[1] - f[0]
    names = np.asarray(dofs["channel"])
    out = []
    for r in range(fn.size):
        w = list(reasons[r])
        bw = zeta[r] * fn[r]
        if df > RESOLUTION[method] * bw:
            w.append(f"frequency resolution {df:.3g} Hz is too coarse for this mode (more than "
                     f"{RESOLUTION[method]:.2g} of zeta*f = {bw:.3g} Hz); damping is unreliable")
        factor = 1.0 if method == "lscf" else 1.5
        close = [j for j in range(fn.size) if j != r and abs(fn[j] - fn[r]) < factor * (bw + zeta[j] * fn[j])]
        if close:
            w.append(f"mode at {fn[close[0]]:.1f} Hz is closer than the modes' bandwidths; "
                     "the -3 dB points are not isolated" if method != "lscf" else
                     f"mode at {fn[close[0]]:.1f} Hz overlaps this one within their bandwidths; "
                     "damping and shapes are strongly correlated")
        near = np.abs(f - fn[r]) <= 2 * bw
        amp = np.abs(const[r]).max(axis=-1) if const.ndim == 3 else np.abs(const[r])
        strong = amp >= STRONG * amp.max()
        if near.sum() >= 3:
            g = lsfd.modal_basis(f[near], [fn[r]], [zeta[r]])[:, 0]
            own = np.abs(g[:, None, None] * const[r][None]).reshape(near.sum(), -1)
            err = np.abs(values[near] - model[near]).reshape(near.sum(), -1)
            mis = np.sqrt(np.sum(err**2, axis=0) / np.sum(own**2, axis=0)).reshape(amp.shape[0], -1).max(axis=1)
            bad = strong & (mis > MISFIT)
            if bad.any():
                w.append(f"the modal model misfits channel(s) {', '.join(names[bad])} by up to {mis[bad].max():.0%} "
                         "at the resonance (clipping, nonlinearity or noise?)")
            if coh is not None:
                low = strong & (coh[near].min(axis=(0, 2)) < COHERENCE)
                if low.any():
                    w.append(f"coherence below {COHERENCE} at the resonance in channel(s) {', '.join(names[low])}")
        lo, hi = zeta_ci[r]
        if not (np.isfinite(lo) and np.isfinite(hi)) or (hi - lo) > CI_WIDTH * zeta[r]:
            w.append(f"damping ratio is uncertain (95% interval {lo:.3g}-{hi:.3g})")
        out.append(w)
    return out
