"""Base acceleration of the shaker table as a function of time.

Every kind of :class:`~hcdamp.dem.coupling.scene.Excitation` is a pure function of absolute time
(s, zero at the start of the excitation, after settling), evaluated element-wise, so a
run cut into chunks (and resumed from a checkpoint) sees exactly the same samples:

* ``linear-sweep``: ``a = A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T)))``;
* ``log-sweep``: ``a = A sin(2 pi f0 T (e^(t ln(f1/f0) / T) - 1) / ln(f1/f0))``;
* ``stepped-sine``: ``A sin(phi)`` at each frequency for ``dwell_s``, phase continuous;
* ``random``: Gaussian noise band-limited to ``[f0, f1]`` by an FFT brick-wall filter,
  scaled to RMS ``A``, drawn once on a grid of ``fs_grid`` (seeded) and interpolated
  linearly in time.

Sines and sweeps start with a raised-cosine onset over the first ``ONSET_CYCLES`` cycles
of the starting frequency (at most a tenth of the duration): a sine switched on at full
amplitude leaves the table with a mean velocity ``A / omega`` and the walls drifting
away, and a transient of every mode.  The acceleration is zero before ``t = 0`` and after
the duration.  Units: m/s^2.
"""

import numpy as np

from hcdamp.data.constants import G

#: Cycles of the first frequency over which sines and sweeps ramp up.
ONSET_CYCLES = 3.0


def onset_time(exc):
    """Length of the raised-cosine onset, s (0 for random excitation)."""
    if exc.kind == "random":
        return 0.0
    f_start = exc.frequencies_hz[0] if exc.kind == "stepped-sine" else exc.f0_hz
    return min(ONSET_CYCLES / f_start, 0.1 * exc.duration_s)


def random_grid(exc, fs_grid):
    """Return the band-limited random acceleration on the grid ``k / fs_grid``, m/s^2.

    Parameters
    ----------
    exc : dem.coupling.scene.Excitation
        ``kind == "random"``; ``amplitude_g`` is the RMS, ``seed`` the generator's seed.
    fs_grid : float
        Grid rate, Hz (the recording rate; at least twice ``f1_hz``).
    """
    n = int(np.ceil(exc.duration_s * fs_grid)) + 2
    rng = np.random.default_rng(exc.seed)
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1.0 / fs_grid)
    spec[(f < exc.f0_hz) | (f > exc.f1_hz)] = 0.0
    a = np.fft.irfft(spec, n)
    return a * (exc.amplitude_g * G / np.sqrt(np.mean(a**2)))


def base_acceleration(exc, t, grid=None, fs_grid=None):
    """Base acceleration at times `t`, m/s^2.

    Parameters
    ----------
    exc : dem.coupling.scene.Excitation
    t : array_like
        Times, s, from the start of the excitation.
    grid, fs_grid : numpy.ndarray, float, optional
        For ``random``: the output of :func:`random_grid` and its rate.

    Returns
    -------
    numpy.ndarray
        Same shape as `t`.
    """
    t = np.asarray(t, dtype=float)
    amp = exc.amplitude_g * G
    on = (t >= 0.0) & (t <= exc.duration_s)
    T = exc.duration_s
    if exc.kind == "linear-sweep":
        phase = 2.0 * np.pi * (exc.f0_hz * t + (exc.f1_hz - exc.f0_hz) * t**2 / (2.0 * T))
        a = amp * np.sin(phase)
    elif exc.kind == "log-sweep":
        k = np.log(exc.f1_hz / exc.f0_hz)
        a = amp * np.sin(2.0 * np.pi * exc.f0_hz * T * np.expm1(t * k / T) / k)
    elif exc.kind == "stepped-sine":
        freqs = np.asarray(exc.frequencies_hz)
        idx = np.clip((t // exc.dwell_s).astype(np.int64), 0, freqs.size - 1)
        start_phase = np.concatenate([[0.0], np.cumsum(2.0 * np.pi * freqs[:-1] * exc.dwell_s)])
        a = amp * np.sin(start_phase[idx] + 2.0 * np.pi * freqs[idx] * (t - idx * exc.dwell_s))
    else:
        a = np.interp(t * fs_grid, np.arange(grid.size), grid)
    t_on = onset_time(exc)
    if t_on > 0:
        a = a * np.where(t < t_on, 0.5 - 0.5 * np.cos(np.pi * np.clip(t, 0.0, t_on) / t_on), 1.0)
    return np.where(on, a, 0.0)


def dwell_schedule(exc):
    """The dwell schedule of a stepped sine, as recording attrs (times from the excitation start).

    Returns
    -------
    dict
        ``dwell_frequencies_hz`` (Hz), ``dwell_starts_s`` and ``dwell_durations_s`` (s), 1-D
        float arrays, one entry per dwell (the attrs the sine-dwell FRF estimator reads); empty
        for the other kinds.
    """
    if exc.kind != "stepped-sine":
        return {}
    n = len(exc.frequencies_hz)
    return {"dwell_frequencies_hz": np.asarray(exc.frequencies_hz, dtype=float),
            "dwell_starts_s": np.arange(n) * float(exc.dwell_s),
            "dwell_durations_s": np.full(n, float(exc.dwell_s))}


def band(exc):
    """The excitation's frequency band ``(low, high)``, Hz: a stepped sine's lowest and highest dwell
    frequency, a sweep's or a random band's ends (in either order of ``f0_hz``, ``f1_hz``)."""
    if exc.kind == "stepped-sine":
        return float(min(exc.frequencies_hz)), float(max(exc.frequencies_hz))
    lo, hi = sorted((exc.f0_hz, exc.f1_hz))
    return float(lo), float(hi)


def band_lines(exc, resolution_hz):
    """The FRF lines of the excitation's band, Hz: a stepped sine's own frequencies (sorted, once
    each), else ``low, low + resolution_hz, ...`` up to ``high`` (:func:`band`)."""
    if exc.kind == "stepped-sine":
        return np.unique(np.asarray(exc.frequencies_hz, float))
    lo, hi = band(exc)
    return np.arange(lo, hi + resolution_hz / 2, resolution_hz)


def dwell_table(exc):
    """The dwell schedule of a stepped sine in the form the EMA's sine-dwell FRF takes (``dwells=`` of
    :func:`hcdamp.ema.frf.estimate_frf`): ``frequency_hz`` (Hz), ``start_s`` and ``duration_s`` (s, from
    the recording's start), as :func:`dwell_schedule`; None for the other kinds."""
    if exc.kind != "stepped-sine":
        return None
    d = dwell_schedule(exc)
    return {"frequency_hz": d["dwell_frequencies_hz"], "start_s": d["dwell_starts_s"],
            "duration_s": d["dwell_durations_s"]}


def instantaneous_frequency(exc, t):
    """Excitation frequency at times `t`, Hz (NaN for random excitation)."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, exc.duration_s)
    T = exc.duration_s
    if exc.kind == "linear-sweep":
        return exc.f0_hz + (exc.f1_hz - exc.f0_hz) * t / T
    if exc.kind == "log-sweep":
        return exc.f0_hz * (exc.f1_hz / exc.f0_hz) ** (t / T)
    if exc.kind == "stepped-sine":
        freqs = np.asarray(exc.frequencies_hz)
        return freqs[np.clip((t // exc.dwell_s).astype(np.int64), 0, freqs.size - 1)]
    return np.full(t.shape, np.nan)
