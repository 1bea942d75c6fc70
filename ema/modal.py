"""Modal identification from an FRF dataset: one entry point, three methods, honest warnings.

``identify(frf, method, band)`` returns the modes schema (:mod:`hcdamp.ema.modes`).

* ``"lscf"``: poly-reference LSCF poles for every order (:mod:`hcdamp.ema.lscf`), stabilization
  diagram and automatic selection (:mod:`hcdamp.ema.stabilization`), then LSFD with residual
  terms and a variable-projection refinement of the poles (:func:`hcdamp.ema.lsfd.refine`); the
  extended residual terms are used where they clearly fit better (:func:`hcdamp.ema.lsfd.choose_residuals`).
* ``"half-power"`` and ``"circle"``: peaks of the mode indicator (:mod:`hcdamp.ema.peaks`), then
  for each mode an SDOF estimate on the FRF with every other mode and the residual terms
  subtracted by LSFD, iterated to a fixed point (:mod:`hcdamp.ema.halfpower`,
  :mod:`hcdamp.ema.circlefit`); channels where the mode is strong are combined, weighted by
  |A|².

Confidence intervals (95%, ``ci="total"``, the modes' ``ci`` attribute says the same) are
estimate ± (1.96 σ_noise + b_model + b_resolution):

* σ_noise — LSCF: the refinement's cluster-robust (sandwich) covariance over blocks of 4
  lines × all channels; SDOF: a wild residual bootstrap whose random unit phase is shared
  by a block of 4 lines *and all channels*, its level pooled over ±8 lines
  (:func:`_level_smoothed`).  Both keep the two correlations of swept-sine
  H1 noise that a per-channel covariance misses: over ~2 neighbouring lines (Welch) and
  between channels (the reference channel's noise enters every H1 alike: 82–90% correlated
  near the resonances of the synthetic sweep).  That miss made the former noise-only
  intervals 2–5× too narrow (coverage 12–71% for LSCF; BENCHMARKS.md, modal session 2).
* b_model — the change of the estimate when the other residual-term model is used
  (classical 1, f² vs extended, :mod:`hcdamp.ema.lsfd`): out-of-band modes and background.
* b_resolution (damping only) — :data:`RESOLUTION_RESIDUAL` (Δf/(ζf))⁴ ζ, the bias the
  resolution correction leaves (measured on the resolution map), or the whole Hann bias
  (2/3)(Δf/(ζf))² ζ when the correction could not be made.

Measured coverage over 30 noise realisations of the paper's sweep (1, 5, 10% noise): 87–100% per
mode and quantity for LSCF and the circle fit, 90–100% for half-power; pooled over the modes
93–96% for every method and level; ``ci="noise"`` gives σ_noise alone.  Not covered: errors
of the FRF estimator itself beyond the window's resolution bias (sweep rate, leakage), and
nonlinearity.  A bootstrap over Welch segments (``ema.frf.estimate_frf(keep_segments=True)``)
is not used: with a sine sweep each line is excited by only ~3 of the ~150 segments, so ~5%
of resampled replicas leave a line unexcited (Poisson(3) = 0) and its FRF undefined.

The window's resolution bias (:mod:`hcdamp.ema.resolution`) is removed from the data for LSCF
and the circle fit, and by the bandwidth formula for half-power.  Every mode carries a
``warning`` when the method is outside its range: resolution Δf > ζf/2, modes closer
than their bandwidths, two modes merged under one peak (half-power/circle: LSCF on the
peak's sub-band finds two poles inside its half-power band), a poor model fit or low
coherence at the resonance (clipping, nonlinearity), or a wide confidence interval.

A failed estimate is no number: a mode the half-power or circle fit cannot estimate (−3 dB
points outside the band, an unresolved peak, a second mode under a merged peak) is listed
with NaN damping and intervals and its ``reason``.  Warning rates (false alarms on clean
modes, misses on the stability maps' failure cases): docs/notes/2026-12-19-estimator-failures.md.
"""

import functools

import numpy as np
from scipy.ndimage import uniform_filter1d
from threadpoolctl import threadpool_limits

from hcdamp.data.errors import InputError
from hcdamp.ema import circlefit, halfpower, lscf, lsfd, peaks, resolution, stabilization
from hcdamp.data.datasets.modes import make_modes

METHODS = ("lscf", "half-power", "circle")
#: Largest Δf/(ζf) each method accepts without a warning: DESIGN's ζf/2 for half-power (its
#: bias formula holds there); the sharpened data of LSCF and the circle fit keep an
#: O((Δf/ζf)⁴) residual bias that reaches ~1% at 0.42 (measured), hence ζf/3.
RESOLUTION = {"half-power": 1 / 2, "circle": 1 / 3, "lscf": 1 / 3}
#: Channels whose modal constant is at least this fraction of the largest take part in SDOF estimates.
STRONG = 0.3
#: Coherence some channel must reach for a line at the ends of the default band to count as excited.
EXCITED_COHERENCE = 0.5
#: Largest relative damping bias (2/3)(Δf/(ζf))² of an uncorrected Hann window a mode may carry without a warning:
#: half the tightest damping target (2%); on clean cases with the window unknown the errors followed the
#: bound (LSCF about half of it, half-power and circle 0.9-1.1 times it).
UNCORRECTED_BIAS = 0.01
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
#: Half-width (lines) over which the bootstrap's residual level is pooled (:func:`_level_smoothed`).
BOOTSTRAP_LEVEL_LINES = 8
#: Half-width of the sub-band (in the SDOF estimate's ζf) searched by LSCF for a second pole under a peak.
MERGED_BAND = 3.0
#: Highest LSCF order of that search.
MERGED_ORDER = 20
#: What the intervals may contain (see :func:`identify`).
CI_KINDS = ("total", "noise")
#: Residual damping bias after the resolution correction, as c in c (Δf/(ζf))⁴ ζ: the resolution map of
#: validation.studies.stability (f = 200 Hz, Δf = 0.5 Hz) gives errors of 0.30 / 1.37% (lscf), 0.81 / 3.52%
#: (circle), 1.34 / 3.75% (half-power) at Δf/(ζf) = 1/3 and 1/2, i.e. c = 0.22-0.25, 0.56-0.66, 0.60-1.09;
#: the largest of each is used.
RESOLUTION_RESIDUAL = {"lscf": 0.25, "circle": 0.66, "half-power": 1.09}
_Z95 = 1.959964


#: Usable frequency lines the identification needs in its band.
MIN_LINES = 20

def _band_lines(f, band, coh):
    """Lines of the band a method can use, and a note of what was left out.

    The 0 Hz line (and any below) is never usable: the SDOF methods and the residual terms
    divide by f, and an FRF has no resonance there.  Without a band given, the leading and
    trailing lines where no channel reaches :data:`EXCITED_COHERENCE` (unexcited by a sweep
    that starts above the first line, or stops below the last) are left out as well: their
    H1 is noise, and its spurious peaks and poles are no modes.

    Returns
    -------
    sel : ndarray of bool, shape (F,)
    notes : list of str
    """
    lo, hi = (f[0], f[-1]) if band is None else (float(band[0]), float(band[1]))
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise InputError(f"band must be FMIN < FMAX, got {lo} {hi}")
    if lo < f[0] - 1e-9 or hi > f[-1] + 1e-9:
        raise InputError(f"band {lo:g}-{hi:g} Hz is outside the FRF's {f[0]:g}-{f[-1]:g} Hz")
    sel = (f >= lo) & (f <= hi)
    notes = []
    if np.any(sel & (f <= 0)):
        sel &= f > 0
        notes.append("the 0 Hz line is left out (no mode there; the estimators divide by f)")
    if band is None and coh is not None and sel.any():
        excited = np.nan_to_num(coh.reshape(coh.shape[0], -1)).max(axis=1) >= EXCITED_COHERENCE
        inside = np.flatnonzero(sel & excited)
        if inside.size:
            trim = sel & ((np.arange(f.size) < inside[0]) | (np.arange(f.size) > inside[-1]))
            if trim.any():
                spans = []
                for side in (f < f[inside[0]], f > f[inside[-1]]):
                    if (trim & side).any():
                        a, b = f[trim & side][[0, -1]]
                        spans.append(f"{a:g}-{b:g} Hz")
                notes.append(f"lines {' and '.join(spans)} are left out: no channel's coherence reaches "
                             f"{EXCITED_COHERENCE:g} there (not excited)")
                sel &= ~trim
    if sel.sum() < MIN_LINES:
        raise InputError(f"band {lo:g}-{hi:g} Hz holds only {int(sel.sum())} usable lines; need at least {MIN_LINES}")
    return sel, notes


def _prepare(frf, band):
    """Validated FRF values in the band: (values (F, O, I), frequency, dofs, coherence, σ², background, notes)."""
    if "frf" not in frf:
        raise InputError("the FRF dataset has no 'frf' variable (FRF schema, docs/formats.md)")
    da = frf["frf"]
    if set(da.dims) != {"frequency", "response", "reference"}:
        raise InputError(f"frf must have dims (frequency, response, reference), got {da.dims}")
    da = da.transpose("frequency", "response", "reference")
    f = np.asarray(da["frequency"].values, dtype=float)
    if f.size < 3 or np.any(np.diff(f) <= 0) or not np.all(np.isfinite(f)):
        raise InputError("FRF frequencies must be finite and increasing, with at least three lines")
    coh = None
    if "coherence" in frf:
        c = frf["coherence"]
        c = c if "reference" in c.dims else c.expand_dims("reference", axis=-1)
        coh = np.asarray(c.transpose("frequency", "response", "reference").values, dtype=float)
    sel, notes = _band_lines(f, band, coh)
    coh = None if coh is None else coh[sel]
    values = np.asarray(da.values[sel], dtype=complex)
    if not np.all(np.isfinite(values)):
        bad = da["response"].values[~np.isfinite(values).all(axis=(0, 2))]
        raise InputError(f"FRF has NaN or infinite values for response(s) {', '.join(map(str, bad))}")
    if not np.any(np.abs(values) > 0):
        raise InputError("the FRF is zero at every line of the band")
    names = [str(c) for c in da["response"].values]
    dofs = {"channel": names}
    for key in ("x", "y", "direction"):
        if key in da.coords and da.coords[key].dims == ("response",):
            dofs[key] = da.coords[key].values
    variance = resolution.frf_kernel_variance(frf)
    background = 1.0 if str(frf.attrs.get("units", "")) == "g/g" else None
    return values, f[sel], dofs, coh, variance, background, notes


@threadpool_limits.wrap(limits=1, user_api="blas")  # small dense problems: threads only cost here
def identify(frf, method="lscf", band=None, *, max_order=60, n_bootstrap=40, seed=0, ci="total"):
    """Identify natural frequencies, damping ratios and shapes from an FRF dataset.

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema: ``frf(frequency, response, reference)`` complex, optional ``coherence``,
        attrs ``window``, ``nperseg``, ``fs`` (for the resolution correction), ``units``.
    method : {"lscf", "half-power", "circle"}
    band : (float, float), optional
        Frequency band (Hz); default the whole FRF without its unexcited ends (:func:`_band_lines`).
        The 0 Hz line is always left out; attrs ``band`` and ``band_note`` say what was used.
    max_order : int
        Highest LSCF denominator order of the stabilization diagram.
    n_bootstrap : int
        Bootstrap replicas for the SDOF methods' intervals.
    seed : int
        Bootstrap seed.
    ci : {"total", "noise"}
        What the 95% intervals contain (module docstring): noise and the systematic bounds
        (default), or the noise part alone.

    Returns
    -------
    xarray.Dataset
        The modes schema (:mod:`hcdamp.ema.modes`), shapes = modal constants A (φΓ for a
        transmissibility) of the first reference, sorted by frequency.  A mode the method
        found but could not estimate has NaN damping and intervals and a ``reason``.

    Raises
    ------
    InputError
        Bad input, no resonance, or a degenerate problem in the band (one line, no traceback).
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    if ci not in CI_KINDS:
        raise InputError(f"unknown interval kind {ci!r}; use one of {', '.join(CI_KINDS)}")
    values, f, dofs, coh, variance, background, band_notes = _prepare(frf, band)
    try:
        return _identify(values, f, dofs, coh, variance, background, band_notes, method, max_order, n_bootstrap,
                         seed, ci)
    except np.linalg.LinAlgError as exc:  # a degenerate least-squares problem: one line, not a traceback
        raise InputError(f"{method}: the identification problem in {f[0]:g}-{f[-1]:g} Hz is degenerate "
                         f"({exc}); choose a band holding the resonances (--band FMIN FMAX)") from None


def _identify(values, f, dofs, coh, variance, background, band_notes, method, max_order, n_bootstrap, seed, ci):
    """:func:`identify` on validated band lines (see there)."""
    notes = []
    if variance is None:
        notes.append("the window's resolution bias is not corrected (window, nperseg or fs unknown, or a window "
                     "with end jumps); the whole bias bound is in the damping interval")
    corrected = values if variance is None else resolution.sharpen(values, f, variance)
    if method == "lscf":
        res = _lscf(corrected, f, max_order)
    else:
        if method == "half-power":
            est = functools.partial(halfpower.estimate, variance=variance or 0.0)
            data = values
        else:
            est, data = circlefit.estimate, corrected
        res = _sdof(data, corrected, f, est, background, n_bootstrap, seed, max_order)
    fn, zeta = res["frequency"], res["damping_ratio"]
    failed = np.array([bool(r) for r in res.get("failed", [""] * fn.size)], dtype=bool)
    half_f, half_z = _Z95 * res["frequency_sd"], _Z95 * res["damping_ratio_sd"]
    text = f"95%: estimate +- (1.96 sd of the noise ({res['noise']})"
    if ci == "total":
        alt_f, alt_z = (np.nan_to_num(np.abs(a - b)) for a, b in zip(res["alternative"], (fn, zeta)))
        half_f = half_f + alt_f
        half_z = half_z + alt_z + _resolution_residual(method, f, fn, zeta, variance)
        text += (" + the change with the other residual-term model (classical 1, f^2 vs extended, "
                 "ema.lsfd) + the resolution-bias residual bound of ema.modal.RESOLUTION_RESIDUAL)")
    else:
        text += "); noise only"
    # failed modes keep their working damping ratio for the fit of the others (compensation), never as a result
    const, _, model = lsfd.fit(corrected, f, fn, zeta, res["powers"])
    zeta_ci = np.stack([zeta - half_z, zeta + half_z], axis=1)
    freq_ci = np.stack([fn - half_f, fn + half_f], axis=1)
    warn = _checks(method, corrected, model, const, f, fn, zeta, zeta_ci, coh, dofs, res["reasons"], failed,
                   corrected_bias=variance is not None)
    reasons = list(res.get("failed", [""] * fn.size))
    for r in np.flatnonzero(failed):
        warn[r] = [f"failed: {reasons[r]}"]
        zeta_ci[r] = freq_ci[r] = np.nan
    zeta = np.where(failed, np.nan, zeta)
    warn = ["; ".join(w) for w in warn]
    shape = const[:, :, np.argmax(np.sum(np.abs(const) ** 2, axis=(0, 1)))]
    return make_modes(fn, zeta, freq_ci, zeta_ci, shape, dofs, warn, method, reason=reasons,
                      band=[float(f[0]), float(f[-1])], band_note="; ".join(band_notes) or None,
                      max_order=max_order if method == "lscf" else None,
                      n_bootstrap=n_bootstrap if method != "lscf" else None,
                      resolution_correction=variance is not None, ci=text,
                      resolution_note=notes[0] if notes else None)


def _resolution_residual(method, f, fn, zeta, variance):
    """Bound on the damping-ratio bias the resolution correction leaves (the whole bias if uncorrected).

    With r² = 3σ²/(ζ f)² (r = Δf/(ζf) for Hann): RESOLUTION_RESIDUAL[method] r⁴ ζ after the
    correction; (2/3) r² ζ (DESIGN's Hann bias, Δf from the lines) when σ² is unknown.
    """
    if variance is None:
        return (2 / 3) * ((f[1] - f[0]) / (zeta * fn)) ** 2 * zeta
    return RESOLUTION_RESIDUAL[method] * (3 * variance / (zeta * fn) ** 2) ** 2 * zeta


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
        :func:`hcdamp.ema.stabilization.diagram` output, over ``pole``.
    """
    values, f, _, _, variance, _, _ = _prepare(frf, band)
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
    classical = lsfd.refine(values, f, fn0, z0)
    # the LSCF pole may be a rough start (fallback): judge the residual terms at the refined poles
    powers = lsfd.choose_residuals(values, f, classical["frequency"], classical["damping_ratio"])
    extended = lsfd.refine(values, f, classical["frequency"], classical["damping_ratio"], lsfd.EXTENDED_POWERS)
    ref, alt = (extended, classical) if powers == lsfd.EXTENDED_POWERS else (classical, extended)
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
        "frequency": fn, "damping_ratio": zeta, "reasons": reasons, "frequency_sd": fs, "damping_ratio_sd": zs,
        "alternative": (alt["frequency"], alt["damping_ratio"]), "powers": powers,
        "noise": "cluster-robust covariance of the variable-projection refinement, clusters of "
                 f"{lsfd.CLUSTER_LINES} lines x all channels",
    }


def _sdof_pass(values, f, fn, zeta, estimator, powers=lsfd.RESIDUAL_POWERS):
    """One pass of isolate-and-estimate over all modes (residual terms of `powers`); returns new (fn, zeta, reasons)."""
    cols = values.reshape(values.shape[0], -1)
    new_f, new_z, reasons = fn.copy(), zeta.copy(), []
    isolated, const = lsfd.isolate(cols, f, fn, zeta, powers)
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


def _candidates(values, corrected, f, background, max_order):
    """Modes for the SDOF methods: peaks of the mode indicator, plus stable LSCF poles no peak stands for.

    A mode weak in the sum over channels beside a strong neighbour is only a shoulder of the
    indicator (no 3 dB prominence) although it is well separated and strong in some channels:
    peak picking alone dropped such modes (two modes 33 Hz apart with bandwidths 13-20 Hz at 5%
    noise).  The LSCF automatic selection on the band finds them; a pole is added when it lies
    outside the half-power bands of every picked peak (two poles under one peak stay one peak,
    for the merged-peak check to name).  A peak with exactly one pole under it starts from that
    pole: the naive half-power start on the uncompensated FRF took a neighbour's flank for the
    mode's (ζ = 0.096 for a ζ = 0.023 mode 26 Hz from a stronger one), and the circle fit's
    lines, chosen from the start, then held both modes and the fit failed.

    Returns
    -------
    fn, zeta : ndarray
        Starting frequencies (Hz) and damping ratios, increasing in frequency.
    """
    idx = peaks.pick(values, f, background=background)
    fn = f[idx].astype(float)
    zeta = np.full(fn.size, 0.01)
    cols = values.reshape(values.shape[0], -1)
    for r, k in enumerate(idx):  # start: naive half-power on the strongest column, no compensation
        c = np.argmax(np.abs(cols[k]))
        z = halfpower.estimate(cols[:, c] - (background or 0.0), f, fn[r], 0.01)[1][0]
        zeta[r] = z if np.isfinite(z) and 0 < z < 0.3 else 0.01
    try:
        sel = stabilization.select(stabilization.diagram(_poles(corrected, f, max_order), (f[0], f[-1])))
    except (InputError, np.linalg.LinAlgError):
        sel = None
    if sel is not None and sel.sizes["mode"]:
        pf, pz = sel["frequency"].values, sel["damping_ratio"].values
        reach = np.maximum(np.maximum(zeta[None, :] * fn[None, :], pz[:, None] * pf[:, None]), 1.5 * (f[1] - f[0]))
        covered = np.abs(pf[:, None] - fn[None, :]) <= reach  # a peak line is only within a line of the mode
        new = ~covered.any(axis=1) if fn.size else np.ones(pf.size, bool)
        one = covered.sum(axis=0) == 1  # a peak with exactly one pole under it: the pole is the better start
        for r in np.flatnonzero(one):
            p = int(np.flatnonzero(covered[:, r])[0])
            if covered[p].sum() == 1:
                fn[r], zeta[r] = pf[p], pz[p]
        fn, zeta = np.concatenate([fn, pf[new]]), np.concatenate([zeta, pz[new]])
    order = np.argsort(fn)
    return fn[order], zeta[order]


def _sdof(values, corrected, f, estimator, background, n_bootstrap, seed, max_order=60, iterations=8):
    """Peak picking (and LSCF poles, :func:`_candidates`), SDOF estimates with neighbour compensation iterated,
    then bootstrap.

    The bootstrap noise e is the residual of the LSFD fit to the resolution-corrected FRF
    (noise, not window bias); replicas are ``values − e + e·v`` with random unit phases v.
    A mode whose estimate fails in every iteration is reported failed (``failed``: the reason),
    its damping ratio only a working value for the compensation of the others.
    """
    fn, zeta = _candidates(values, corrected, f, background, max_order)
    if fn.size == 0:
        raise InputError(f"no resonance peak in {f[0]:g}-{f[-1]:g} Hz")
    cols = values.reshape(values.shape[0], -1)
    ever = np.zeros(fn.size, bool)
    why_failed = [set() for _ in fn]
    for _ in range(iterations):
        new_f, new_z, reasons = _sdof_pass(values, f, fn, zeta, estimator)
        failed = ~np.isfinite(new_z)
        ever |= ~failed
        for r in np.flatnonzero(failed):
            why_failed[r].update(reasons[r])
        new_f[failed], new_z[failed] = fn[failed], zeta[failed]
        done = np.all(np.abs(new_f / fn - 1) < 1e-7) and np.all(np.abs(new_z / zeta - 1) < 1e-5)
        fn, zeta = new_f, new_z
        if done:
            break
    fail_text = [""] * fn.size
    for r in np.flatnonzero(failed):
        if ever[r]:
            reasons[r].append("the estimate did not converge; the last iterate is reported")
        else:
            fail_text[r] = (("; ".join(sorted(why_failed[r])) or "the estimate failed")
                            + " (no damping ratio; the frequency is the unrefined start: the peak line or LSCF pole; "
                            "use LSCF or a wider band)")
            reasons[r] = []
    corr = corrected.reshape(cols.shape)
    resid = _level_smoothed(corr - lsfd.fit(corr, f, fn, zeta)[2])
    rng = np.random.default_rng(seed)
    n_block = -(-resid.shape[0] // BOOTSTRAP_BLOCK)
    boot = []
    for _ in range(n_bootstrap):
        # one random phase per block of lines, shared by every column, keeps the noise's correlation
        # between neighbouring lines and between channels (the reference channel's noise is common to all)
        phase = np.repeat(np.exp(2j * np.pi * rng.random((n_block, 1))), BOOTSTRAP_BLOCK, axis=0)[: resid.shape[0]]
        bf, bz, _ = _sdof_pass(cols + resid * (phase - 1), f, fn, zeta, estimator)
        boot.append((bf, bz))
    boot = np.array(boot).reshape(n_bootstrap, 2, fn.size)  # (B, 2, R)
    with np.errstate(invalid="ignore"):
        sd = np.nanstd(boot, axis=0, ddof=1) if n_bootstrap > 1 else np.full((2, fn.size), np.nan)
    alt_f, alt_z, _ = _sdof_pass(cols, f, fn, zeta, estimator, lsfd.EXTENDED_POWERS)  # the other residual model
    extra_f, extra_z, extra_why = [], [], []
    for r in range(fn.size):
        text, pf, pz = _merged(corrected, f, fn[r], zeta[r])
        reasons[r] += text
        # the other poles under a merged peak are modes the method cannot estimate: listed, not dropped
        for k in np.argsort(np.abs(pf - fn[r]))[1:]:
            if np.all(np.abs(np.r_[fn, extra_f] - pf[k]) > 1.5 * (f[1] - f[0])):
                extra_f.append(pf[k]), extra_z.append(pz[k])
                extra_why.append(f"merged with the mode at {fn[r]:.1f} Hz under one peak of the mode indicator; "
                                 "the -3 dB methods cannot separate them (the estimate there covers both; use LSCF)")
    nan = np.full(len(extra_f), np.nan)
    out = {"failed": fail_text + extra_why, "frequency": np.r_[fn, extra_f], "damping_ratio": np.r_[zeta, extra_z],
           "reasons": reasons + [[] for _ in extra_f], "frequency_sd": np.r_[sd[0], nan],
           "damping_ratio_sd": np.r_[sd[1], nan], "alternative": (np.r_[alt_f, nan], np.r_[alt_z, nan])}
    order = np.argsort(out["frequency"], kind="stable")
    out = {k: ([v[i] for i in order] if isinstance(v, list) else tuple(a[order] for a in v) if isinstance(v, tuple)
               else v[order]) for k, v in out.items()}
    out.update(powers=lsfd.RESIDUAL_POWERS,
               noise=f"wild residual bootstrap, {n_bootstrap} replicas, one random phase per block of "
                     f"{BOOTSTRAP_BLOCK} lines shared by all channels, level pooled over "
                     f"±{BOOTSTRAP_LEVEL_LINES} lines")
    return out


def _level_smoothed(resid, half_width=BOOTSTRAP_LEVEL_LINES):
    """The residuals with each line's magnitude raised to the RMS over ±`half_width` lines where that is larger.

    The LSFD fit absorbs part of the noise at the lines near a resonance, where it has most
    leverage, so their residuals understate the noise that the SDOF estimates rest on (the
    peak, the −3 dB points).  Pooling the level with the neighbouring lines' (phases kept, so
    the channel correlation stays) restored the half-power frequency interval of the 162.7 Hz
    mode at 10% noise: median half-width +28%, coverage 0.80 → 0.93 (BENCHMARKS.md, modal
    session 3).  A line whose own residual is larger (a sharp resonance's systematic remnant)
    keeps it: averaging that away lowered the circle fit's coverage at 1% noise.
    """
    power = np.abs(resid) ** 2
    level = np.maximum(power, uniform_filter1d(power, size=2 * half_width + 1, axis=0, mode="nearest"))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(power > 0, resid * np.sqrt(level / power), 0.0)


def _merged(values, f, fn, zeta):
    """Merged-peak check of one SDOF estimate: LSCF poles on the sub-band fn ± MERGED_BAND ζ fn.

    Two modes closer than ~2 ζf merge into one peak of the mode indicator; the −3 dB methods
    then fit one wide mode where there are two, and no neighbour is left to be "close" to.
    LSCF separates them down to ~1.5 ζf (validation.studies.ema_maps): two or more stable poles
    inside the peak's half-power band fn ± ζ fn give the warning sentence.

    Returns
    -------
    sentences : list of str
        The warning, or empty.
    frequency, damping_ratio : ndarray
        The poles inside the half-power band when there are two or more (else empty).
    """
    none = ([], np.empty(0), np.empty(0))
    if not (np.isfinite(fn) and np.isfinite(zeta)):
        return none
    df = f[1] - f[0]
    half = max(MERGED_BAND * zeta * fn, 10 * df)
    sel = np.abs(f - fn) <= half
    if sel.sum() < 20:
        return none
    try:
        orders = _poles(values[sel], f[sel], MERGED_ORDER)
        found = stabilization.select(stabilization.diagram(orders, (f[sel][0], f[sel][-1])))
    except (InputError, np.linalg.LinAlgError):
        return none
    poles, damping = found["frequency"].values, found["damping_ratio"].values
    keep = np.abs(poles - fn) <= zeta * fn
    order = np.argsort(poles[keep])
    inside, inside_z = poles[keep][order], damping[keep][order]
    if inside.size < 2:
        return none
    return ([f"merged peak: LSCF finds {inside.size} modes ({', '.join(f'{p:.1f}' for p in inside)} Hz) inside this "
             f"peak's half-power band {fn - zeta * fn:.1f}-{fn + zeta * fn:.1f} Hz; the single-mode estimate covers "
             "them all (use LSCF)"], inside, inside_z)


def _checks(method, values, model, const, f, fn, zeta, zeta_ci, coh, dofs, reasons, failed=None, corrected_bias=True):
    """Per-mode warning sentences (see module docstring); `failed` modes' working damping is no bandwidth.

    Without the resolution correction (``corrected_bias`` False: window unknown) a mode warns when a Hann
    window's bias (2/3)(Δf/(ζf))² ζ would exceed :data:`UNCORRECTED_BIAS` of ζ.
    """
    failed = np.zeros(fn.size, bool) if failed is None else failed
    df = f[1] - f[0]
    names = np.asarray(dofs["channel"])
    out = []
    for r in range(fn.size):
        w = list(reasons[r])
        bw = zeta[r] * fn[r]
        if df > RESOLUTION[method] * bw:
            w.append(f"frequency resolution {df:.3g} Hz is too coarse for this mode (more than "
                     f"{RESOLUTION[method]:.2g} of zeta*f = {bw:.3g} Hz); damping is unreliable")
        hann = (2 / 3) * (df / bw) ** 2
        if not corrected_bias and hann > UNCORRECTED_BIAS:
            w.append(f"the window's resolution bias is not corrected (window unknown or with end jumps): up to "
                     f"+{hann:.1%} on the damping ratio for a Hann window")
        factor = 1.0 if method == "lscf" else 1.5
        close = [j for j in range(fn.size)
                 if j != r and not failed[j] and abs(fn[j] - fn[r]) < factor * (bw + zeta[j] * fn[j])]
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
