"""Where the EMA methods break, beyond resolution: damping error against noise and mode separation.

Both maps use exact quasi-stationary sweeps (:func:`hcdamp.ema.synth.simulate_sweep`, rate
below ``SWEEP_FACTOR (ζ f)²`` Hz/s as in :mod:`hcdamp.validation.studies.stability`) of
one-sensor modal models, at an FRF resolution fine enough (Δf/(ζf) = 1/8) that
resolution is not the issue:

* :func:`noise_map` - one mode; white noise from 0.5% to 20% of the channel RMS, several
  seeds; the median and worst relative damping error, and how often the method warned.
* :func:`separation_map` - two equal modes of equal damping approaching each other:
  separation ``(f2 - f1) / (ζ f1)``; mean damping error over both (a lost mode counts
  100%, :func:`hcdamp.validation.pipeline.damping_error`) and whether the close-mode warning
  of :func:`hcdamp.ema.modal.identify` fired (it fires below ``3 ζf`` for half-power and the
  circle fit, ``2 ζf`` for LSCF), and whether the merged-peak warning of the half-power and
  circle fits fired (LSCF finds two poles inside one peak's half-power band).
"""

import time
import warnings

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from hcdamp.data.errors import InputError
from hcdamp.ema.frf import estimate_frf
from hcdamp.ema.modal import METHODS, identify
from hcdamp.ema.synth import simulate_sweep
from hcdamp.validation.pipeline import damping_error
from hcdamp.validation.studies.stability import SWEEP_FACTOR, modal_model

#: Text of :func:`hcdamp.ema.modal.identify`'s close-mode warnings (half-power/circle, LSCF).
CLOSE_WARNINGS = ("closer than the modes' bandwidths", "overlaps this one within their bandwidths")
#: Text of :func:`hcdamp.ema.modal.identify`'s merged-peak warning (half-power/circle).
MERGED_WARNING = "merged peak"


def _identify_all(model, methods, zeta, frequency_hz, noise, seed):
    """Sweep `model`, estimate the FRF at Δf = ζf/8, identify with each method (warnings recorded)."""
    resolution = zeta * frequency_hz / 8
    fs = 2 ** int(np.ceil(np.log2(4 * frequency_hz)))
    f0, f1 = 0.5 * frequency_hz, 1.5 * frequency_hz
    duration = max(20.0, 8 / resolution, (f1 - f0) / (SWEEP_FACTOR * (zeta * frequency_hz) ** 2))
    rec = simulate_sweep(model, fs=fs, duration=duration, f0=f0, f1=f1, noise=noise, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        frf = estimate_frf(rec, resolution=resolution)
    out = {}
    for m in methods:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                out[m] = identify(frf, m, (0.7 * frequency_hz, 1.3 * frequency_hz))
            except (InputError, np.linalg.LinAlgError):  # the method broke: an empty result
                out[m] = xr.Dataset({"frequency": ("mode", []), "damping_ratio": ("mode", []),
                                     "warning": ("mode", [])})
    return out


def noise_map(noise=(0.005, 0.02, 0.05, 0.1, 0.2), methods=METHODS, seeds=(0, 1, 2), frequency_hz=200.0,
              damping_ratio=0.01, progress=None):
    """Relative damping error of each method over the noise level (one mode).

    Returns
    -------
    xarray.Dataset
        Over (noise, method): ``median_error`` and ``max_error`` (|relative|, over seeds; a
        lost mode counts 1), ``warned_fraction``; attrs the settings and ``cpu_s``.
    """
    if not (len(noise) and len(seeds) and min(noise) >= 0 and 0 < damping_ratio < 1 and frequency_hz > 0):
        raise InputError("the noise map needs noise levels >= 0, seeds, 0 < damping ratio < 1 and f > 0 Hz")
    step = progress or (lambda label: None)
    t0 = time.process_time()
    truth = modal_model([frequency_hz], [damping_ratio])
    err = np.full((len(noise), len(methods), len(seeds)), np.nan)
    warned = np.zeros(err.shape, bool)
    for i, n in enumerate(noise):
        step(f"noise {n:.1%}")
        for s, seed in enumerate(seeds):
            found = _identify_all(truth, methods, damping_ratio, frequency_hz, n, seed)
            for j, m in enumerate(methods):
                err[i, j, s] = damping_error(found[m], truth)[0]
                warned[i, j, s] = any(bool(str(w)) for w in found[m]["warning"].values)
    dims = ("noise", "method")
    return xr.Dataset(
        {"median_error": (dims, np.median(err, axis=2), {"units": "1"}),
         "max_error": (dims, err.max(axis=2), {"units": "1"}),
         "warned_fraction": (dims, warned.mean(axis=2), {"units": "1"})},
        coords={"noise": list(noise), "method": list(methods)},
        attrs={"frequency_hz": frequency_hz, "damping_ratio": damping_ratio, "seeds": len(seeds),
               "resolution_ratio": 1 / 8, "cpu_s": time.process_time() - t0},
    )


def separation_map(separation=(1.0, 2.0, 3.0, 4.0, 6.0, 10.0), methods=METHODS, frequency_hz=200.0,
                   damping_ratio=0.01, noise=0.005, seed=0, progress=None):
    """Mean damping error of two equal modes over their separation (f2 - f1)/(ζ f1).

    Returns
    -------
    xarray.Dataset
        Over (separation, method): ``damping_error`` (mean over both modes, a lost mode
        counts 1), ``found`` (0-2), ``warned`` (a close-mode warning fired), ``merged`` (the merged-peak
        warning fired), ``any_warning``; attrs the settings and ``cpu_s``.
    """
    if not (len(separation) and min(separation) > 0 and 0 < damping_ratio < 1 and frequency_hz > 0):
        raise InputError("the separation map needs separations > 0, 0 < damping ratio < 1 and f > 0 Hz")
    step = progress or (lambda label: None)
    t0 = time.process_time()
    err = np.full((len(separation), len(methods)), np.nan)
    found = np.zeros(err.shape, int)
    warned = np.zeros(err.shape, bool)
    merged = np.zeros(err.shape, bool)
    any_warning = np.zeros(err.shape, bool)
    bw = damping_ratio * frequency_hz
    for i, sep in enumerate(separation):
        step(f"separation {sep:g} ζf")
        truth = modal_model([frequency_hz, frequency_hz + sep * bw], [damping_ratio, damping_ratio])
        res = _identify_all(truth, methods, damping_ratio, frequency_hz, noise, seed)
        for j, m in enumerate(methods):
            err[i, j], found[i, j] = damping_error(res[m], truth)
            warned[i, j] = any(c in str(w) for w in res[m]["warning"].values for c in CLOSE_WARNINGS)
            merged[i, j] = any(MERGED_WARNING in str(w) for w in res[m]["warning"].values)
            any_warning[i, j] = any(bool(str(w)) for w in res[m]["warning"].values)
    dims = ("separation", "method")
    return xr.Dataset(
        {"damping_error": (dims, err, {"units": "1"}), "found": (dims, found), "warned": (dims, warned),
         "merged": (dims, merged), "any_warning": (dims, any_warning)},
        coords={"separation": list(separation), "method": list(methods)},
        attrs={"frequency_hz": frequency_hz, "damping_ratio": damping_ratio, "noise": noise, "seed": seed,
               "resolution_ratio": 1 / 8, "close_threshold": {"lscf": 2.0, "half-power": 3.0, "circle": 3.0},
               "cpu_s": time.process_time() - t0},
    )


def ema_maps_figure(noise_ds, separation_ds):
    """Left: |damping error| vs noise; right: mean error vs separation, warnings marked."""
    fig = Figure(figsize=(10.0, 4.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for j, m in enumerate(noise_ds["method"].values):
        ax1.plot(100 * np.asarray(noise_ds["noise"].values), 100 * noise_ds["median_error"].values[:, j], "-o",
                 color=f"C{j}", ms=4, label=f"{m} (median)")
        ax1.plot(100 * np.asarray(noise_ds["noise"].values), 100 * noise_ds["max_error"].values[:, j], ":",
                 color=f"C{j}", label=f"{m} (worst of {noise_ds.attrs['seeds']})")
    for j, m in enumerate(separation_ds["method"].values):
        s, e = separation_ds["separation"].values, 100 * separation_ds["damping_error"].values[:, j]
        w, loud = separation_ds["warned"].values[:, j], separation_ds["any_warning"].values[:, j]
        other = loud & ~w
        ax2.plot(s, e, "-", color=f"C{j}", label=str(m))
        ax2.scatter(s[~loud], e[~loud], color=f"C{j}", s=28)
        ax2.scatter(s[w], e[w], facecolors="none", edgecolors=f"C{j}", s=40)
        ax2.scatter(s[other], e[other], marker="x", color=f"C{j}", s=40)
        ax2.axvline(separation_ds.attrs["close_threshold"][str(m)], color=f"C{j}", ls=":", lw=1)
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    ax1.set_xlabel("noise (% of channel RMS)")
    ax1.set_ylabel("|damping error| (%)")
    ax1.set_title(f"One mode, {noise_ds.attrs['frequency_hz']:g} Hz, ζ = {noise_ds.attrs['damping_ratio']:g}, "
                  "Δf = ζf/8", fontsize=9)
    ax2.set_xlabel("separation (f2 - f1) / (ζ f1)")
    ax2.set_ylabel("mean |damping error| of both modes (%)")
    ax2.set_title("Two equal modes (hollow: close-mode warning, x: another warning; dotted: threshold)",
                  fontsize=8)
    return fig
