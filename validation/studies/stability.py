"""Where the EMA methods break: damping error against the resolution ratio Δf/(ζf).

Each case is one mode (f_n, ζ) seen by one sensor, swept exactly by
:func:`hcdamp.ema.synth.simulate_sweep` slowly enough to be quasi-stationary (rate below
``SWEEP_FACTOR (ζ f_n)²`` Hz/s), with white noise, then processed at a fixed FRF
resolution Δf: only ζ changes, so the map isolates the resolution ratio.  For each
method the map records the relative damping error and whether
:func:`hcdamp.ema.modal.identify` warned about the resolution; the thresholds it warns at
(:data:`hcdamp.ema.modal.RESOLUTION`) are tested against this map (tests/validation/test_studies.py).
"""

import time
import warnings

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from hcdamp.ema.frf import estimate_frf
from hcdamp.ema.modal import METHODS, RESOLUTION, identify
from hcdamp.ema.synth import simulate_sweep

#: Sweep rate limit as a multiple of (ζ f_n)² (Hz/s): a linear sweep this slow distorts a resonance by < ~0.5%.
SWEEP_FACTOR = 20.0
#: Text of :func:`hcdamp.ema.modal.identify`'s resolution warning.
RESOLUTION_WARNING = "frequency resolution"


def modal_model(frequency_hz, damping_ratio, amplitude=None):
    """A one-sensor modal model of the given modes (:func:`hcdamp.ema.synth.default_modes` layout).

    Parameters
    ----------
    frequency_hz, damping_ratio : sequence of float
        Natural frequencies (Hz) and damping ratios of the modes.
    amplitude : sequence of float, optional
        Modal constants at the sensor (default 1 each).
    """
    f = [float(v) for v in np.atleast_1d(frequency_hz)]
    amp = [1.0] * len(f) if amplitude is None else [float(v) for v in np.atleast_1d(amplitude)]
    return xr.Dataset(
        {"frequency": ("mode", f, {"units": "Hz"}),
         "damping_ratio": ("mode", [float(v) for v in np.atleast_1d(damping_ratio)], {"units": "1"}),
         "modal_constant": (("mode", "channel"), [[a] for a in amp], {"units": "1"})},
        coords={"mode": np.arange(1, len(f) + 1), "label": ("mode", [f"({k},1)" for k in range(1, len(f) + 1)]),
                "channel": ["1Z"], "x": ("channel", [0.0]), "y": ("channel", [0.0]), "direction": ("channel", ["+Z"])},
    )


def one_mode(frequency_hz, damping_ratio, amplitude=1.0):
    """A one-mode, one-sensor modal model (:func:`modal_model` of one mode)."""
    return modal_model([frequency_hz], [damping_ratio], [amplitude])


def resolution_map(ratios=(0.1, 0.2, 0.33, 0.5, 1.0, 2.0), methods=METHODS, frequency_hz=200.0, resolution_hz=0.5,
                   noise=0.005, seed=0, max_duration_s=200.0, progress=None):
    """Damping error and resolution warnings of each method over Δf/(ζf).

    Parameters
    ----------
    ratios : sequence of float
        Resolution ratios Δf/(ζ f_n); ζ = Δf/(ratio f_n).
    methods : sequence of str
    frequency_hz : float
        Natural frequency f_n, Hz.
    resolution_hz : float
        FRF line spacing Δf, Hz (Hann, overlap 2/3).
    noise : float
        Noise, fraction of channel RMS.
    seed : int
    max_duration_s : float
        Longest sweep (the slowest, least damped case), s.
    progress : callable, optional

    Returns
    -------
    xarray.Dataset
        Over (ratio, method): ``damping_error`` (relative, signed; NaN for a null estimate), ``warned``
        (bool: the resolution warning, or a null estimate),
        ``threshold`` (the method's :data:`hcdamp.ema.modal.RESOLUTION`) and over ratio
        ``damping_ratio``, ``sweep_s``; attrs the settings and ``cpu_s``.
    """
    step = progress or (lambda label: None)
    t0 = time.process_time()
    fs = 2 ** int(np.ceil(np.log2(4 * frequency_hz)))
    f0, f1 = 0.5 * frequency_hz, 1.5 * frequency_hz
    err = np.full((len(ratios), len(methods)), np.nan)
    warned = np.zeros_like(err, dtype=bool)
    zetas, sweeps = [], []
    for i, r in enumerate(ratios):
        zeta = resolution_hz / (r * frequency_hz)
        duration = min(max_duration_s, max(20.0, (f1 - f0) / (SWEEP_FACTOR * (zeta * frequency_hz) ** 2)))
        zetas.append(zeta)
        sweeps.append(duration)
        step(f"Δf/(ζf) = {r:g}: sweep {duration:.0f} s")
        rec = simulate_sweep(one_mode(frequency_hz, zeta), fs=fs, duration=duration, f0=f0, f1=f1, noise=noise,
                             seed=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frf = estimate_frf(rec, resolution=resolution_hz)
        band = (frequency_hz * 0.7, frequency_hz * 1.3)
        for j, m in enumerate(methods):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                modes = identify(frf, m, band)
            if modes.sizes["mode"] == 0:
                continue
            k = int(np.argmin(np.abs(modes["frequency"].values - frequency_hz)))
            err[i, j] = modes["damping_ratio"].values[k] / zeta - 1
            # a null estimate (the method failed and said why) is as loud as the resolution warning
            warned[i, j] = (RESOLUTION_WARNING in str(modes["warning"].values[k])
                            or not np.isfinite(modes["damping_ratio"].values[k]))
    return xr.Dataset(
        {"damping_error": (("ratio", "method"), err, {"units": "1", "long_name": "zeta_identified / zeta - 1"}),
         "warned": (("ratio", "method"), warned),
         "threshold": ("method", [RESOLUTION[m] for m in methods]),
         "damping_ratio": ("ratio", zetas, {"units": "1"}), "sweep_s": ("ratio", sweeps, {"units": "s"})},
        coords={"ratio": list(ratios), "method": list(methods)},
        attrs={"frequency_hz": frequency_hz, "resolution_hz": resolution_hz, "noise": noise, "fs_hz": fs,
               "window": "hann", "overlap": 2 / 3, "cpu_s": time.process_time() - t0},
    )


def stability_figure(ds):
    """|damping error| vs Δf/(ζf) per method, warning thresholds as vertical lines, warned cases hollow."""
    fig = Figure(figsize=(7.0, 4.6), layout="constrained")
    ax = fig.subplots()
    r = ds["ratio"].values
    for j, m in enumerate(ds["method"].values):
        e = np.abs(ds["damping_error"].values[:, j]) * 100
        w = ds["warned"].values[:, j]
        ax.plot(r, e, "-", color=f"C{j}", label=str(m))
        ax.scatter(r[~w], e[~w], color=f"C{j}", s=30)
        ax.scatter(r[w], e[w], facecolors="none", edgecolors=f"C{j}", s=40)
        ax.axvline(float(ds["threshold"].values[j]), color=f"C{j}", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("resolution ratio Δf / (ζ f)")
    ax.set_ylabel("|damping error| (%)")
    ax.set_title(f"Where the methods break (f = {ds.attrs['frequency_hz']:g} Hz, Δf = {ds.attrs['resolution_hz']:g} Hz;"
                 " hollow = warned, dotted = warning threshold)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig
