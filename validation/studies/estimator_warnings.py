"""Calibration of the estimators' warnings: false alarms on clean modes, misses on known failures.

A warning is worth something only where the estimate is at risk.  Two rates measure that:

* **false-alarm rate** - of the modes a method estimates *accurately* (damping within
  :data:`TOL`, frequency within :data:`FTOL`) on clean, well-separated synthetic cases
  (:func:`clean_case`: random frequencies at least :data:`CLEAN_SEPARATION` ζf apart, random
  damping and shapes, Δf ≤ ζf/4, 0.5-1% noise), the fraction that carry a warning;
* **miss rate** - of the true modes a method gets *wrong* (lost, or damping outside
  :data:`TOL`) on the failure cases of the stability maps (:func:`failure_cases`: resolution
  Δf/(ζf) ≥ 1/2, noise 10-20%, two modes 1-2 ζf apart; :mod:`hcdamp.validation.studies.stability`,
  :mod:`hcdamp.validation.studies.ema_maps`), the fraction with neither a warning nor a null estimate.

:func:`score` classifies every (case, method, true mode); the bench
``tests/bench/bench_estimator_failures.py`` runs many seeds, the tests a few.
"""

import warnings

import numpy as np

from hcdamp.data.errors import InputError
from hcdamp.ema.frf import estimate_frf
from hcdamp.ema.modal import METHODS, identify
from hcdamp.ema.synth import random_modes, simulate_sweep
from hcdamp.validation.studies.stability import SWEEP_FACTOR, modal_model

#: Damping tolerance per method (the accuracy targets of the EMA tests).
TOL = {"lscf": 0.02, "circle": 0.02, "half-power": 0.03}
#: Frequency tolerance of an accurate estimate.
FTOL = 1e-3
#: Smallest separation of the clean cases' modes, in the larger ζf of the two.
CLEAN_SEPARATION = 8.0
#: A reported mode stands for a true one within this relative frequency distance.
MATCH = 0.03


def _frf(model, fs, f0, f1, duration, noise, seed, resolution=None, band=None):
    """Exact sweep of `model`, then its Hann H1 FRF (library warnings silenced)."""
    rec = simulate_sweep(model, fs=fs, duration=duration, f0=f0, f1=f1, noise=noise, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        kwargs = {"band": band} if resolution is None else {"band": band, "resolution": resolution}
        return estimate_frf(rec, **kwargs)


def clean_case(seed, n_modes=5, n_channels=8, window_known=True):
    """A clean case: `n_modes` random, well-separated modes in 150-900 Hz, 8 channels, 0.5-1% noise.

    With ``window_known=False`` the FRF's window is "unknown" and ``nperseg`` 0, as an FRF read
    from a Universal File: no resolution correction is possible.

    Returns
    -------
    truth : xarray.Dataset
        The modal model (:func:`hcdamp.ema.synth.random_modes`).
    frf : xarray.Dataset
        Its FRF (Δf = 0.5 Hz, band 120-980 Hz).
    """
    rng = np.random.default_rng(seed)
    fn, zeta = [], []
    while len(fn) < n_modes:
        f, z = rng.uniform(150.0, 900.0), rng.uniform(0.008, 0.025)
        if all(abs(f - g) > CLEAN_SEPARATION * max(z * f, y * g) for g, y in zip(fn, zeta)):
            fn.append(f), zeta.append(z)
    order = np.argsort(fn)
    truth = random_modes(np.array(fn)[order], np.array(zeta)[order], n_channels=n_channels, seed=seed)
    frf = _frf(truth, 2560.0, 100.0, 1000.0, 60.0, rng.uniform(0.005, 0.01), seed, band=(120.0, 980.0))
    if not window_known:
        frf.attrs.update(window="unknown", nperseg=0)
    return truth, frf


def failure_cases(seed=0):
    """The failure cases of the stability maps (one sensor, f = 200 Hz, ζ = 0.01 unless the case sets ζ).

    Yields
    ------
    name : str
    truth : xarray.Dataset
    frf : xarray.Dataset
    band : (float, float)
    """
    fn, zeta = 200.0, 0.01
    fs, f0, f1 = 1024.0, 0.5 * fn, 1.5 * fn
    band = (0.7 * fn, 1.3 * fn)
    for ratio in (0.5, 1.0, 2.0):  # resolution map: Δf = 0.5 Hz, ζ = Δf/(ratio f)
        z = 0.5 / (ratio * fn)
        truth = modal_model([fn], [z])
        duration = min(200.0, max(20.0, (f1 - f0) / (SWEEP_FACTOR * (z * fn) ** 2)))
        yield f"resolution {ratio:g}", truth, _frf(truth, fs, f0, f1, duration, 0.005, seed, 0.5), band
    res = zeta * fn / 8
    duration = max(20.0, 8 / res, (f1 - f0) / (SWEEP_FACTOR * (zeta * fn) ** 2))
    for noise in (0.1, 0.2):  # noise map
        truth = modal_model([fn], [zeta])
        yield f"noise {noise:.0%}", truth, _frf(truth, fs, f0, f1, duration, noise, seed, res), band
    for sep in (1.0, 1.5, 2.0):  # separation map
        truth = modal_model([fn, fn + sep * zeta * fn], [zeta, zeta])
        yield f"separation {sep:g} zf", truth, _frf(truth, fs, f0, f1, duration, 0.005, seed, res), band


def score(truth, frf, band=None, methods=METHODS, n_bootstrap=20):
    """Classify each method's result for every true mode.

    Returns
    -------
    list of dict
        Per (method, true mode): ``method``, ``frequency`` (true, Hz), ``status`` - "accurate",
        "wrong" (damping outside :data:`TOL` or frequency outside :data:`FTOL`), "lost" (no reported
        mode within :data:`MATCH`), "null" (the matched mode's damping is null) or "error" (InputError) -
        and ``flagged`` (the matched mode warns or is null; for a lost mode: any reported mode warns).
    """
    rows = []
    for m in methods:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                md = identify(frf, m, band, n_bootstrap=n_bootstrap)
        except InputError:
            rows += [{"method": m, "frequency": float(f0), "status": "error", "flagged": True}
                     for f0 in truth["frequency"].values]
            continue
        f, z = md["frequency"].values, md["damping_ratio"].values
        w = [str(v) for v in md["warning"].values]
        for f0, z0 in zip(truth["frequency"].values, truth["damping_ratio"].values):
            k = int(np.argmin(np.abs(f - f0))) if f.size else -1
            if k < 0 or abs(f[k] / f0 - 1) > MATCH:
                rows.append({"method": m, "frequency": float(f0), "status": "lost", "flagged": any(w)})
            elif not np.isfinite(z[k]):
                rows.append({"method": m, "frequency": float(f0), "status": "null", "flagged": True})
            else:
                ok = abs(z[k] / z0 - 1) < TOL[m] and abs(f[k] / f0 - 1) < FTOL
                rows.append({"method": m, "frequency": float(f0), "status": "accurate" if ok else "wrong",
                             "flagged": bool(w[k])})
    return rows


def rates(rows, method=None):
    """False-alarm rate (flagged among accurate), miss rate (unflagged among the rest) and their counts.

    Returns
    -------
    dict
        ``accurate``, ``false_alarms``, ``false_alarm_rate``, ``failures``, ``misses``, ``miss_rate``
        (NaN where the denominator is 0).
    """
    rows = [r for r in rows if method is None or r["method"] == method]
    acc = [r for r in rows if r["status"] == "accurate"]
    bad = [r for r in rows if r["status"] != "accurate"]  # wrong, lost, null, error: null and error are flagged
    fa, miss = sum(r["flagged"] for r in acc), sum(not r["flagged"] for r in bad)
    return {"accurate": len(acc), "false_alarms": fa, "false_alarm_rate": fa / len(acc) if acc else np.nan,
            "failures": len(bad), "misses": miss, "miss_rate": miss / len(bad) if bad else np.nan}
