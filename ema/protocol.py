"""The one identification protocol: band per mode and pole selection, for a test and a virtual test alike.

A measured FRF (``hcdamp modal``) and a simulated one (``hcdamp simulate``, the
hypotheses study) go through the same calls, so that their damping ratios compare
like with like:

* without expected modes (``hcdamp modal``'s default): :func:`hcdamp.ema.modal.identify`
  on the whole band, every identified mode reported (:func:`identify_band`);
* with expected modes (frequencies, optional labels; :func:`identify_expected`):
  **band per mode** (:func:`mode_bands`): edges at the geometric means of neighbouring
  expected frequencies, the outer edges mirrored in log frequency, clipped to the FRF's
  band; **each method** of :data:`METHODS` runs :func:`hcdamp.ema.modal.identify` on all
  responses in that band; **pole selection** (:func:`pick_mode`): the identified mode
  nearest the expected frequency inside the band, none there (or one whose damping is
  only a starting guess, or an LSCF pole whose 95% damping interval reaches zero) is no
  number with its reason.  The **identification spread**
  of a mode is max - min over the finite values of the three methods (and relative to
  their median): the identification uncertainty of that mode.

The estimator-free comparison beside it: the peak transmissibility of each band at each
sensor (:func:`peak_transmissibility`) and the peak-equivalent damping
``zeta_eq = zeta_bare * T_bare / T`` (:func:`peak_equivalent`), and the paper's own
reading of one |T| peak (:func:`half_power_peak`).

The damping point estimates do not depend on the bootstrap replicas (they only widen
the intervals), so a noise-free virtual test asks for one replica (:data:`N_BOOTSTRAP`).
docs/theory.md ("One identification protocol") states the protocol for readers.
"""

import warnings

import numpy as np
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.ema.modal import METHODS, identify

#: Parts of an ema.modal warning saying that the reported damping is not an estimate.
FAILED_WARNINGS = ("failed in every iteration", "did not converge")
#: Largest relative distance between the expected frequency and the identified mode taken for it.
#: A model's resonance is a few % off a test's (the source paper's fourth mode: 24 Hz in 880, 2.7%);
#: a mode further away is another mode in the band (an unexpected one, or the expected one was
#: not identified), and taking it would report its damping as the expected mode's.
FREQUENCY_TOLERANCE = 0.2
#: Parts of a warning saying that two identified modes share one resonance (split or merged):
#: the reported damping is at risk (:func:`at_risk`).
RISK_WARNINGS = ("closer than the modes' bandwidths", "shares the half-power band", "overlaps this one")
#: Bootstrap replicas of a noise-free virtual test (intervals unused; point estimates unchanged).
N_BOOTSTRAP = 1
#: The protocol in one sentence each (attrs of :func:`identify_expected`, JSON of the commands).
PROTOCOL = {
    "bands": "per expected mode: edges at the geometric means of neighbouring expected frequencies, outer edges "
             "mirrored in log f, clipped to the FRF's band",
    "pole_selection": "per method, the identified mode nearest the expected frequency inside its band; none, one "
                      "more than 20% from the expected frequency, a starting guess, or an LSCF pole whose 95% damping "
                      "interval reaches zero is no number with its reason",
    "identification_spread": "max - min of the finite half-power, circle and LSCF damping ratios of the mode "
                             "(relative: over their median)",
}


def identify_band(frf, method="lscf", band=None, **kwargs):
    """The protocol without expected modes: every mode `method` identifies in `band` (``hcdamp modal``'s default).

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema.
    method : {"lscf", "half-power", "circle"}
    band : (float, float), optional
        Hz (default: :func:`hcdamp.ema.modal.identify`'s).
    **kwargs
        Passed to :func:`hcdamp.ema.modal.identify` (``max_order``, ``n_bootstrap``, ``seed``, ``ci``).

    Returns
    -------
    xarray.Dataset
        The modes schema.
    """
    return identify(frf, method, band, **kwargs)


def frf_band(frf):
    """The FRF's band (first line above 0 Hz, last line), Hz."""
    f = np.asarray(frf["frequency"].values, float)
    f = f[f > 0]
    if f.size == 0:
        raise InputError("the FRF has no line above 0 Hz")
    return float(f[0]), float(f[-1])


def mode_bands(frequency_hz, f_lo_hz, f_hi_hz):
    """One analysis band per expected mode (the protocol every estimator uses).

    The edges between neighbouring modes are the geometric means of their frequencies;
    the outer edges mirror the nearest inner edge in log frequency (``f_1^2 / b_12``),
    and every edge is clipped to the solved band.  A single mode gets ``f/1.5 .. 1.5 f``.
    On the paper's centre patch the excited modes are the odd-odd ones (the others have
    no base participation), so each band holds one excited mode.

    Parameters
    ----------
    frequency_hz : array_like
        Expected frequencies, Hz (any order).
    f_lo_hz, f_hi_hz : float
        The FRF's band, Hz.

    Returns
    -------
    numpy.ndarray
        ``(M, 2)`` band edges, Hz, in the order of `frequency_hz`.
    """
    f = np.asarray(frequency_hz, float)
    order = np.argsort(f)
    fs = f[order]
    inner = np.sqrt(fs[:-1] * fs[1:])
    lo = np.concatenate([[fs[0] ** 2 / inner[0]] if inner.size else [fs[0] / 1.5], inner])
    hi = np.concatenate([inner, [fs[-1] ** 2 / inner[-1]] if inner.size else [fs[-1] * 1.5]])
    edges = np.stack([np.clip(lo, f_lo_hz, f_hi_hz), np.clip(hi, f_lo_hz, f_hi_hz)], axis=1)
    out = np.empty_like(edges)
    out[order] = edges
    return out


def _pick(modes, target_hz, band):
    """:func:`pick_mode` with the index of the mode taken (-1 for none)."""
    f = np.asarray(modes["frequency"].values, float)
    z = np.asarray(modes["damping_ratio"].values, float)
    warn = [str(w) for w in modes["warning"].values] if "warning" in modes else [""] * f.size
    inside = np.isfinite(f) & (f >= band[0]) & (f <= band[1])
    if not inside.any():
        return -1, np.nan, np.nan, f"no estimate in {band[0]:.0f}-{band[1]:.0f} Hz ({f.size} found)"
    i = int(np.flatnonzero(inside)[np.argmin(np.abs(f[inside] - target_hz))])
    failed = next((w for w in warn[i].split("; ") if any(k in w for k in FAILED_WARNINGS)), "")
    if failed or not np.isfinite(z[i]):  # ema.modal names a failed estimate's cause in `reason`
        why = str(modes["reason"].values[i]) if "reason" in modes else ""
        return i, np.nan, np.nan, failed or why or "no finite damping ratio"
    # an LSCF interval reaching zero damping: the data do not hold this pole.  LSCF only: its interval is the
    # refinement's covariance, the same for any bootstrap count, so a test (40 replicas) and a noise-free
    # virtual test (1) select alike; the SDOF methods' intervals exist only with replicas
    if modes.attrs.get("method") == "lscf" and "damping_ratio_ci" in modes:
        lo, hi = np.asarray(modes["damping_ratio_ci"].values[i], float).ravel()[:2]
        if np.isfinite(lo) and lo <= 0:
            return i, np.nan, np.nan, (f"the pole at {f[i]:.1f} Hz (zeta {z[i]:.3g}) is not identified: its 95% damping "
                                       f"interval {lo:.3g}-{hi:.3g} reaches zero")
    if abs(f[i] - target_hz) > FREQUENCY_TOLERANCE * target_hz:
        return -1, np.nan, np.nan, (f"the nearest estimate in {band[0]:.0f}-{band[1]:.0f} Hz, at {f[i]:.1f} Hz, is "
                                    f"{abs(f[i] / target_hz - 1):.0%} from the expected {target_hz:.1f} Hz (more than "
                                    f"{FREQUENCY_TOLERANCE:.0%}): another mode")
    return i, float(f[i]), float(z[i]), ""


def pick_mode(modes, target_hz, band):
    """The identified mode nearest `target_hz` inside `band`: (frequency, damping, reason).

    Parameters
    ----------
    modes : xarray.Dataset
        Modes schema (:func:`hcdamp.ema.modal.identify`).
    target_hz : float
        The expected frequency of the mode, Hz.
    band : (float, float)
        The mode's band, Hz.

    Returns
    -------
    tuple
        ``(frequency Hz, damping ratio, reason)``; NaN and a reason when no finite
        estimate lies in the band, or the nearest one is more than
        :data:`FREQUENCY_TOLERANCE` from `target_hz` (another mode), or when its warning says that its
        damping is not an estimate (:data:`FAILED_WARNINGS`: e.g. the SDOF methods'
        starting guess reported after every iteration failed), or when its 95% damping
        interval reaches zero (LSCF only: its interval does not depend on the bootstrap replicas) (a pole the data do not hold: LSCF's looser fallback pole on a
        band without a resonance, measured on an analytic FRF at zeta 0.009 with interval
        -1.76..1.78).
    """
    return _pick(modes, target_hz, band)[1:]


def _identify_in(frf, method, band, target, n_bootstrap, kwargs):
    """One method in one mode's band: (frequency, damping, ci (2,), warning, reason)."""
    nan2 = np.full(2, np.nan)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = identify(frf, method, band=(float(band[0]), float(band[1])), n_bootstrap=n_bootstrap, **kwargs)
    except (InputError, np.linalg.LinAlgError, ValueError) as exc:
        return np.nan, np.nan, nan2, "", f"{method} failed: {exc}"
    if found is None or found.sizes.get("mode", 0) == 0:
        return np.nan, np.nan, nan2, "", f"{method} found no mode in {band[0]:.0f}-{band[1]:.0f} Hz"
    i, f, z, why = _pick(found, target, band)
    ci = nan2
    if not why and "damping_ratio_ci" in found:
        ci = np.asarray(found["damping_ratio_ci"].values[i], float).ravel()[:2]
    warn = str(found["warning"].values[i]) if (i >= 0 and "warning" in found and not why) else ""
    if not why and "overlaps this one" not in warn:  # ema.modal's own overlap warning already says it
        warn = "; ".join(w for w in (warn, split_warning(found, i, band)) if w)
    return f, z, ci, warn, why


def split_warning(modes, i, band):
    """A warning when another identified mode shares the half-power band of mode `i` ("" otherwise).

    Two identified modes whose half-power bands overlap (``|f_j - f_i| < zeta_i f_i + zeta_j f_j``)
    inside one expected mode's band are one resonance split in two or two modes merged in one
    peak: the nearer one is reported, and its damping is at risk (seen as a circle fit reporting
    zeta 0.065 where half-power and LSCF gave 0.017 on one resonance).

    Parameters
    ----------
    modes : xarray.Dataset
        Modes schema (``frequency`` Hz, ``damping_ratio``).
    i : int
        The mode reported.
    band : (float, float)
        The expected mode's band, Hz.
    """
    f = np.asarray(modes["frequency"].values, float)
    z = np.asarray(modes["damping_ratio"].values, float)
    if not (np.isfinite(f[i]) and np.isfinite(z[i])):
        return ""
    near = [j for j in range(f.size) if j != i and np.isfinite(f[j]) and np.isfinite(z[j])
            and band[0] <= f[j] <= band[1] and abs(f[j] - f[i]) < z[i] * f[i] + z[j] * f[j]]
    if not near:
        return ""
    others = ", ".join(f"{f[j]:.1f} Hz (zeta {z[j]:.3g})" for j in near)
    return (f"another mode at {others} shares the half-power band of the one reported at {f[i]:.1f} Hz "
            f"(zeta {z[i]:.3g}): one resonance split in two or two merged, the damping is at risk")


def at_risk(warning):
    """Whether an identification warning says the damping is at risk (:data:`RISK_WARNINGS`)."""
    return any(part in str(warning) for part in RISK_WARNINGS)


def ema_damping(frf, method, bands, targets_hz, n_bootstrap=N_BOOTSTRAP):
    """Damping of each expected mode by one EMA method, in its band (:func:`mode_bands`, :func:`pick_mode`).

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema (a measurement, or :func:`hcdamp.dem.coupling.harmonic.harmonic_balance`'s solution).
    method : {"half-power", "circle", "lscf"}
    bands : numpy.ndarray
        ``(M, 2)`` bands, Hz.
    targets_hz : array_like
        ``(M,)`` expected frequencies, Hz.
    n_bootstrap : int
        Bootstrap replicas of the SDOF methods (intervals only).

    Returns
    -------
    zeta : numpy.ndarray
        ``(M,)`` damping ratios, NaN where no estimate.
    reasons : list of str
        Per mode, "" or why there is no number.
    warnings : list of str
        Per mode, "" or the warning of the value reported (:func:`at_risk` tells whether it
        puts the damping at risk).
    """
    data = frf[[v for v in ("frf", "coherence") if v in frf]].assign_attrs(frf.attrs)
    out = [_identify_in(data, method, b, t, n_bootstrap, {}) for b, t in zip(bands, targets_hz)]
    return np.array([o[1] for o in out], float).reshape(-1), [o[4] for o in out], [o[3] for o in out]


def spread(values):
    """Identification spread of one mode: (max - min, (max - min) / median, reason) over the finite values.

    Fewer than two finite values give NaN and the reason.
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return np.nan, np.nan, f"{v.size} finite estimate(s); a spread needs two"
    d = float(v.max() - v.min())
    return d, d / float(np.median(v)), ""


def identify_expected(frf, expected_hz, labels=None, band=None, methods=METHODS, n_bootstrap=N_BOOTSTRAP, **kwargs):
    """The protocol with expected modes: each method in each mode's band, the pole nearest, the spread.

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema.
    expected_hz : array_like
        ``(M,)`` expected frequencies, Hz (a model's resonances, or the engineer's list).
    labels : sequence of str, optional
        Mode names (default ``"1".."M"``).
    band : (float, float), optional
        Outer band, Hz (default :func:`frf_band`); each mode's band lies inside it.
    methods : sequence of str
        Of :data:`hcdamp.ema.modal.METHODS`.
    n_bootstrap : int
        Bootstrap replicas (intervals only): 1 for a noise-free virtual test, the modal
        default (40) for a measurement.
    **kwargs
        Passed to :func:`hcdamp.ema.modal.identify` (``max_order``, ``seed``, ``ci``).

    Returns
    -------
    xarray.Dataset
        Over ``mode`` x ``estimator``: ``damping_ratio``, ``frequency`` (Hz), ``reason``
        ("" when a number), ``warning``; over ``mode`` x ``estimator`` x ``bound``:
        ``damping_ratio_ci``; over ``mode``: ``expected_frequency`` (Hz), ``band``
        (mode, edge), ``identification_spread``, ``identification_spread_relative`` and
        ``spread_reason``; coord ``label``; attrs :data:`PROTOCOL`.
    """
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not len(methods):
        raise InputError(f"unknown method(s) {unknown}; use some of {', '.join(METHODS)}")
    target = np.asarray(expected_hz, float).reshape(-1)
    if target.size == 0 or not np.all(np.isfinite(target) & (target > 0)):
        raise InputError(f"expected mode frequencies must be positive and finite, got {list(target)}")
    lo, hi = frf_band(frf) if band is None else (float(band[0]), float(band[1]))
    bands = mode_bands(target, lo, hi)
    labels = [str(k + 1) for k in range(target.size)] if labels is None else [str(s) for s in labels]
    if len(labels) != target.size:
        raise InputError(f"{len(labels)} labels for {target.size} expected modes")
    M, E = target.size, len(methods)
    zeta, freq = np.full((M, E), np.nan), np.full((M, E), np.nan)
    ci = np.full((M, E, 2), np.nan)
    reason, warn = np.full((M, E), "", dtype=object), np.full((M, E), "", dtype=object)
    data = frf[[v for v in ("frf", "coherence") if v in frf]].assign_attrs(frf.attrs)
    for j, method in enumerate(methods):
        for k in range(M):
            freq[k, j], zeta[k, j], ci[k, j], warn[k, j], reason[k, j] = _identify_in(
                data, method, bands[k], target[k], n_bootstrap, kwargs)
    sp = [spread(zeta[k]) for k in range(M)]
    return xr.Dataset(
        {"damping_ratio": (("mode", "estimator"), zeta, {"units": "1"}),
         "frequency": (("mode", "estimator"), freq, {"units": "Hz"}),
         "damping_ratio_ci": (("mode", "estimator", "bound"), ci, {"units": "1"}),
         "reason": (("mode", "estimator"), reason),
         "warning": (("mode", "estimator"), warn),
         "expected_frequency": ("mode", target, {"units": "Hz"}),
         "band": (("mode", "edge"), bands, {"units": "Hz"}),
         "identification_spread": ("mode", [s[0] for s in sp], {"units": "1"}),
         "identification_spread_relative": ("mode", [s[1] for s in sp], {"units": "1"}),
         "spread_reason": ("mode", np.array([s[2] for s in sp], dtype=object))},
        coords={"mode": np.arange(M), "label": ("mode", labels), "estimator": list(methods),
                "bound": ["lo", "hi"], "edge": ["lo", "hi"]},
        attrs=dict(PROTOCOL, n_bootstrap=int(n_bootstrap)),
    )


def json_number(v):
    """A float for JSON, None for NaN."""
    v = float(v)
    return v if np.isfinite(v) else None


def mode_record(ident, k):
    """One expected mode of :func:`identify_expected` as JSON-ready keys (the same for a test and a model).

    Returns
    -------
    dict
        ``damping_by_estimator`` and ``frequency_by_estimator`` ({method: value or None}),
        ``damping_by_estimator_reason`` ({method: why} for the failed ones),
        ``damping_by_estimator_warning`` ({method: warning} where the estimate is at risk), ``band_hz``,
        ``identification_spread``, ``identification_spread_relative`` (and
        ``identification_spread_reason`` when they are None).
    """
    row = ident.isel(mode=k)
    methods = [str(e) for e in ident["estimator"].values]
    value = {e: json_number(row["damping_ratio"].sel(estimator=e)) for e in methods}
    out = {"damping_by_estimator": value,
           "damping_by_estimator_reason": {e: str(row["reason"].sel(estimator=e).values) or "no finite estimate"
                                           for e in methods if value[e] is None},
           "frequency_by_estimator": {e: json_number(row["frequency"].sel(estimator=e)) for e in methods},
           "damping_by_estimator_warning": {e: str(row["warning"].sel(estimator=e).values) for e in methods
                                            if str(row["warning"].sel(estimator=e).values)},
           "band_hz": [float(v) for v in row["band"].values],
           "identification_spread": json_number(row["identification_spread"]),
           "identification_spread_relative": json_number(row["identification_spread_relative"])}
    if out["identification_spread"] is None:
        out["identification_spread_reason"] = str(row["spread_reason"].values)
    return out


def peak_transmissibility(frf, bands):
    """Largest |T| of each band at each sensor (first reference).

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema (transmissibility, g/g).
    bands : numpy.ndarray
        ``(M, 2)`` bands, Hz.

    Returns
    -------
    peak : numpy.ndarray
        ``(M, S)`` peak |transmissibility| per band and sensor (g/g), NaN for an empty band.
    """
    f = frf["frequency"].values
    T = np.abs(frf["frf"].isel(reference=0).transpose("frequency", "response").values)
    out = np.full((len(bands), T.shape[1]), np.nan)
    for k, (lo, hi) in enumerate(bands):
        sel = (f >= lo) & (f <= hi)
        if sel.any():
            out[k] = T[sel].max(axis=0)
    return out


def half_power_peak(frf, bands, sensor):
    """Half-power damping of the raw transmissibility peak of each band at one sensor.

    The paper's reading: the -3 dB bandwidth of the |transmissibility| peak, nothing
    subtracted (:func:`hcdamp.ema.halfpower.estimate` with its exact SDOF bandwidth relation,
    fed ``T w^2`` so that it reads |T|; the peak is searched over the whole band and
    both -3 dB points must lie inside it).

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema.
    bands : numpy.ndarray
        ``(M, 2)`` bands, Hz.
    sensor : array_like of int
        ``(M,)`` sensor index per mode.

    Returns
    -------
    zeta : numpy.ndarray
        ``(M,)``, NaN where no estimate.
    reasons : list of str
    """
    from hcdamp.ema.halfpower import estimate

    f = frf["frequency"].values
    T = frf["frf"].isel(reference=0).transpose("frequency", "response").values
    zeta, reasons = np.full(len(bands), np.nan), []
    for k, ((lo, hi), s) in enumerate(zip(bands, sensor)):
        sel = (f >= lo) & (f <= hi)
        if sel.sum() < 3:
            reasons.append("fewer than three lines in the band")
            continue
        # an absolute transmissibility is Omega^2 times a receptance near the resonance (its numerator
        # Omega^2 + 2i zeta Omega w is constant to O(zeta)), while estimate() takes an accelerance and
        # divides by w^2: multiply by w^2 so that the bandwidth is read on |T| itself, as a test
        # engineer reads it (on |T|/w^2 the flat-topped peak of a strongly damped mode has no -3 dB points)
        fb = f[sel]
        h = T[sel, s] * (2 * np.pi * fb) ** 2
        f0 = float(fb[np.argmax(np.abs(T[sel, s]))])
        # zeta0 sets the peak search to +-3 zeta0 f0: the whole band
        _, z, why = estimate(h[:, None], fb, f0, max(hi - f0, f0 - lo) / (3 * f0))
        zeta[k] = z[0]
        reasons.append("; ".join(why))
    return zeta, reasons


def peak_equivalent(peak, peak_bare, zeta_bare):
    """Estimator-free damping ``zeta_eq = zeta_bare * T_bare / T`` at the mode's strongest sensor.

    For a linear SDOF under base excitation the peak transmissibility is
    ``1/(2 zeta)`` to O(zeta^2), so this returns the mode's own damping (within 1% up to
    zeta = 0.05; 5% low at 0.15); for a nonlinear mode it is the damping of the linear
    mode with the same resonant amplification.

    Parameters
    ----------
    peak, peak_bare : numpy.ndarray
        ``(M, S)`` peak |T| per mode band and sensor, loaded and bare (:func:`peak_transmissibility`).
    zeta_bare : array_like
        ``(M,)`` bare-plate damping ratios.

    Returns
    -------
    zeta_eq : numpy.ndarray
        ``(M,)``.
    sensor : numpy.ndarray
        ``(M,)`` index of the sensor used (largest loaded peak).
    """
    peak, peak_bare = np.asarray(peak, float), np.asarray(peak_bare, float)
    s = np.nanargmax(peak, axis=1)
    rows = np.arange(peak.shape[0])
    return np.asarray(zeta_bare, float) * peak_bare[rows, s] / peak[rows, s], s
