"""Sine-dwell (stepped-sine) FRFs: the first harmonic of each response over the reference, per dwell.

A stepped-sine test holds the excitation at one frequency for a dwell, then steps to
the next.  After the transient of the step has died out the responses are periodic
at the dwell frequency (plus harmonics where the structure is nonlinear), and the FRF
at that frequency is the ratio of the complex amplitudes of the first harmonics of
response and reference.  Shaker labs measure nonlinear damping this way: each line is
taken at one known excitation level, without the leakage and averaging of Welch.

Estimation per dwell (:func:`estimate_dwell_frf`):

1. discard the transient: the first `settle_fraction` of the dwell (default half),
   or `settle_cycles` cycles when given;
2. keep the largest whole number of cycles left (at least :data:`MIN_CYCLES`, else
   a one-line InputError naming the dwell and the numbers);
3. least-squares fit of a constant and cos/sin of the first :data:`HARMONICS`
   harmonics (those below Nyquist) to every channel over those cycles — over whole
   cycles the columns are orthogonal and the fit equals a synchronous DFT, so it is
   exact for a periodic signal whatever the sampling rate;
4. FRF = X₁(response) / X₁(reference), converted like Welch FRFs (:mod:`hcdamp.ema.frftype`);
5. steadiness check: the same ratio over the first and the second half of those cycles;
   a relative change of |FRF| above :data:`STEADY_TOLERANCE` warns (dwell too short for
   the damping, or a drifting response).

The schedule (frequency, start and duration of each dwell, s from the recording's
first sample) comes from the recording attrs ``dwell_frequencies_hz``,
``dwell_starts_s``, ``dwell_durations_s`` (written by the simulator's virtual
recording of a stepped-sine scene), from a CSV file (:func:`read_schedule_csv`), or,
when neither is given, is detected from the reference's zero crossings
(:func:`detect_schedule`; refused in one line unless each detected dwell is a clean
sine).

Why not scipy or a package: scipy has no sine-dwell estimator, and a least-squares fit
of a few columns is a dozen lines of numpy (normal equations, see :func:`harmonic_fit`).
"""

import csv
import warnings

import numpy as np
import scipy.signal
from threadpoolctl import threadpool_limits

from hcdamp.data.datasets.frf import make_frf
from hcdamp.data.datasets.recording import DWELL_ATTRS
from hcdamp.data.errors import InputError
from hcdamp.ema import frftype
from hcdamp.ema import recording as _rec

#: Recording attrs that carry a dwell schedule.
ATTRS = DWELL_ATTRS

#: CSV columns of a dwell schedule file.
CSV_COLUMNS = ("frequency_hz", "start_s", "duration_s")

#: Whole cycles that must remain in a dwell after its transient is discarded.
MIN_CYCLES = 10

#: Default share of each dwell discarded as transient.
SETTLE_FRACTION = 0.5

#: Harmonics fitted (the first is the FRF; the others measure the distortion).
HARMONICS = 5

#: Relative change of |FRF| between the two halves of a dwell's fitted cycles above which
#: the dwell is not steady (the transient has not died out, or the response drifts).
STEADY_TOLERANCE = 0.05

#: Residual of the reference's fit (relative to its first harmonic's RMS) above which
#: the reference is not a sine at the dwell frequency and the line is NaN.
REFERENCE_RESIDUAL = 0.5


def has_schedule(rec):
    """True when a recording carries the three dwell attrs."""
    return all(k in rec.attrs for k in ATTRS)


def schedule(frequencies_hz, starts_s, durations_s, source="dwell schedule"):
    """A validated dwell schedule.

    Parameters
    ----------
    frequencies_hz, starts_s, durations_s : array_like, 1-D, same length
        Dwell frequency (Hz), start (s from the recording's first sample) and
        duration (s) of each dwell.
    source : str
        Where the schedule came from, for the messages.

    Returns
    -------
    dict
        ``frequency_hz``, ``start_s``, ``duration_s`` as float arrays.

    Raises
    ------
    InputError
        Different lengths, no dwell, non-finite or non-positive values, negative
        starts, or overlapping dwells.
    """
    arrays = [np.atleast_1d(np.asarray(v, dtype=float)) for v in (frequencies_hz, starts_s, durations_s)]
    if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 1:
        raise InputError(f"{source}: dwell frequencies, starts and durations must be 1-D of one length, "
                         f"got {', '.join(str(a.size) for a in arrays)}")
    f, start, dur = arrays
    if f.size == 0:
        raise InputError(f"{source}: no dwells")
    if not all(np.all(np.isfinite(a)) for a in arrays) or np.any(f <= 0) or np.any(dur <= 0) or np.any(start < 0):
        raise InputError(f"{source}: dwell frequencies and durations must be positive and starts non-negative")
    order = np.argsort(start, kind="stable")
    end = start[order] + dur[order]
    if np.any(start[order][1:] < end[:-1] - 1e-9):
        k = int(np.flatnonzero(start[order][1:] < end[:-1] - 1e-9)[0])
        raise InputError(f"{source}: dwell at {f[order][k + 1]:g} Hz starts at {start[order][k + 1]:g} s, "
                         f"before the previous dwell ends ({end[k]:g} s)")
    return {"frequency_hz": f, "start_s": start, "duration_s": dur}


def schedule_attrs(sched):
    """The recording attrs (:data:`ATTRS`) of a schedule."""
    return dict(zip(ATTRS, (np.asarray(sched[k], dtype=float) for k in ("frequency_hz", "start_s", "duration_s"))))


def read_schedule_csv(path):
    """Read a dwell schedule CSV with header ``frequency_hz,start_s,duration_s``.

    Raises
    ------
    InputError
        Missing columns or non-numeric cells (one line naming the file).
    """
    source = str(path)
    with open(path, encoding="utf-8", newline="") as fh:
        rows = [r for r in csv.reader(line for line in fh if line.strip() and not line.startswith("#"))]
    if not rows:
        raise InputError(f"{source}: empty dwell schedule; expected header {','.join(CSV_COLUMNS)}")
    header = [h.strip().lower() for h in rows[0]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise InputError(f"{source}: dwell schedule needs columns {','.join(CSV_COLUMNS)} (missing {', '.join(missing)})")
    cols = [header.index(c) for c in CSV_COLUMNS]
    try:
        table = np.array([[float(r[i]) for i in cols] for r in rows[1:]], dtype=float).reshape(-1, 3)
    except (ValueError, IndexError):
        raise InputError(f"{source}: dwell schedule has a short row or a cell that is not a number") from None
    return schedule(table[:, 0], table[:, 1], table[:, 2], source)


def fit_window(fs, frequency, start, duration, settle_fraction=SETTLE_FRACTION, settle_cycles=None,
               min_cycles=MIN_CYCLES, where="dwell"):
    """Samples kept in one dwell after the transient, as whole cycles.

    Parameters
    ----------
    fs : float
        Sampling rate (Hz).
    frequency, start, duration : float
        The dwell (Hz, s, s).
    settle_fraction : float
        Share of the dwell discarded (ignored when `settle_cycles` is given).
    settle_cycles : float, optional
        Cycles discarded instead.
    min_cycles : int
        Whole cycles needed after the transient.
    where : str
        Names the schedule for the message.

    Returns
    -------
    first, count : int
        First sample and number of samples of the kept cycles.
    cycles : int
        Whole cycles kept.

    Raises
    ------
    InputError
        Fewer than `min_cycles` whole cycles left, or the frequency at or above
        Nyquist (message names the dwell, its length, the settling and the need).
    """
    if frequency >= fs / 2:
        raise InputError(f"{where}: dwell at {frequency:g} Hz is at or above Nyquist ({fs / 2:g} Hz)")
    settle = settle_cycles / frequency if settle_cycles is not None else settle_fraction * duration
    cycles = int(np.floor((duration - settle) * frequency + 1e-9))
    if cycles < min_cycles:
        need = (min_cycles / frequency + (settle_cycles or 0) / frequency) if settle_cycles is not None \
            else min_cycles / frequency / (1 - settle_fraction)
        how = f"{settle_cycles:g} settling cycles" if settle_cycles is not None else \
            f"the first {settle_fraction:.0%} discarded as transient"
        raise InputError(
            f"{where}: dwell at {frequency:g} Hz of {duration:g} s leaves {max(cycles, 0)} whole cycles after "
            f"{how}; the sine-dwell FRF needs {min_cycles} (a dwell of at least {need:.3g} s)"
        )
    first = int(np.ceil((start + settle) * fs - 1e-6))
    count = int(round(cycles / frequency * fs))
    return first, count, cycles


def check_schedule(sched, fs, n_samples=None, settle_fraction=SETTLE_FRACTION, settle_cycles=None,
                   min_cycles=MIN_CYCLES, where="dwell schedule"):
    """Check every dwell can be estimated (before any signal exists, e.g. before a simulation).

    Raises
    ------
    InputError
        The first dwell too short (:func:`fit_window`) or, with `n_samples`, ending
        after the recording.
    """
    for f, s, d in zip(sched["frequency_hz"], sched["start_s"], sched["duration_s"]):
        first, count, _ = fit_window(fs, f, s, d, settle_fraction, settle_cycles, min_cycles, where)
        if n_samples is not None and first + count > n_samples:
            raise InputError(f"{where}: dwell at {f:g} Hz ends at {s + d:g} s, after the recording's "
                             f"{n_samples / fs:g} s")


def harmonic_fit(x, fs, frequency, first, harmonics=HARMONICS):
    """Least-squares fit of a constant and `harmonics` harmonics of `frequency`.

    Parameters
    ----------
    x : ndarray, shape (channel, sample)
        Samples (float64), starting at sample `first` of the recording.
    fs, frequency : float
        Hz.
    first : int
        Index of ``x[:, 0]`` in the recording (sets the common time origin).
    harmonics : int
        Harmonics fitted (limited to those below Nyquist).

    Returns
    -------
    phasors : complex ndarray, shape (channel, harmonic)
        Complex amplitudes X_k (peak), ``x ≈ c + Σ Re(X_k exp(i k ω t))``, t from the
        recording's first sample.
    residual_rms : ndarray, shape (channel,)
        RMS of what the fit leaves (noise and higher harmonics).
    ac_rms : ndarray, shape (channel,)
        RMS of x about its mean.
    """
    n_h = max(1, min(int(harmonics), int(np.ceil(fs / (2 * frequency))) - 1))
    t = (first + np.arange(x.shape[1])) / fs
    arg = 2 * np.pi * frequency * np.outer(t, np.arange(1, n_h + 1))
    design = np.hstack([np.ones((t.size, 1)), np.cos(arg), np.sin(arg)])
    # normal equations: over whole cycles the columns are orthogonal (Gram matrix diag(n, n/2, ...)),
    # so this is as accurate as an SVD least squares and 100x cheaper (lstsq took 0.2 s per dwell)
    with threadpool_limits(limits=1, user_api="blas"):  # small dense problems: threads only cost here
        coef = np.linalg.solve(design.T @ design, design.T @ x.T)
    residual = x.T - design @ coef
    phasors = (coef[1:n_h + 1] - 1j * coef[n_h + 1:]).T
    return phasors, np.sqrt(np.mean(residual**2, axis=0)), np.std(x, axis=1)


#: Relative change of the per-cycle frequency that separates two dwells when detecting a schedule.
DETECT_STEP = 2e-3

#: Reference fit residual (over its first harmonic's RMS) every detected dwell must stay under.
DETECT_RESIDUAL = 0.05


def _cycles(x, fs):
    """Upward zero-crossing times (s) of `x` with hysteresis (a tenth of its RMS), linearly interpolated."""
    h = 0.1 * np.sqrt(np.mean(x**2))
    state = np.where(x > h, 1, np.where(x < -h, -1, 0))
    idx = np.flatnonzero(state)
    if idx.size < 2:
        return np.empty(0)
    s = state[idx]
    ups = idx[1:][(s[1:] == 1) & (s[:-1] == -1)]  # first sample above +h after one below -h
    out = []
    for k in ups:
        j = k - 1
        while j > 0 and x[j] > 0:  # back to the last non-positive sample
            j -= 1
        if x[j + 1] != x[j]:
            out.append((j - x[j] / (x[j + 1] - x[j])) / fs)
    return np.asarray(out)


def detect_schedule(x, fs, min_cycles=MIN_CYCLES, source="recording"):
    """Dwell schedule of a stepped sine from its reference signal, or a one-line refusal.

    The per-cycle frequency (from upward zero crossings with hysteresis, median of 5
    cycles) is grouped into runs that stay within :data:`DETECT_STEP` (or four times the
    noise's cycle-to-cycle jitter, if larger) of their mean; runs
    of at least `min_cycles` cycles are dwells, their frequency the cycle count over the
    run's length.  The result is only
    returned if every dwell's reference is a sine at that frequency (fit residual under
    :data:`DETECT_RESIDUAL`); anything else (random or swept excitation, steps finer than
    the noise allows) raises, asking for the schedule.

    Parameters
    ----------
    x : ndarray
        Reference samples (any unit).
    fs : float
        Sampling rate (Hz).

    Returns
    -------
    dict
        A :func:`schedule` (starts at the first crossing of each run, times from sample 0).

    Raises
    ------
    InputError
        No sound schedule found.
    """
    ask = (f"give the dwell schedule: --dwells FILE.csv (columns {','.join(CSV_COLUMNS)}) or the recording "
           f"attrs {', '.join(ATTRS)}")
    x = np.asarray(x, dtype=np.float64) - np.mean(x)
    tau = _cycles(x, fs)
    if tau.size < min_cycles + 1:
        raise InputError(f"{source}: no dwell schedule, and the reference holds no sine to detect one from; {ask}")
    # per-cycle frequency, median of 5 cycles (keeps the steps sharp, removes most of the noise's jitter);
    # a run grows while a cycle stays within DETECT_STEP of the run's mean; runs of one frequency split by
    # an outlying cycle or two are merged again
    raw = np.log(1.0 / np.diff(tau))
    log_f = scipy.signal.medfilt(raw, 5)
    # the noise's cycle-to-cycle jitter of the raw frequencies (robust: median absolute step;
    # steps between dwells are rare); the median of 5 keeps about half of it
    jitter = 1.4826 * np.median(np.abs(np.diff(raw))) / np.sqrt(2)
    tol = max(DETECT_STEP, 4 * jitter)
    runs, a, total = [], 0, log_f[0]
    for k in range(1, log_f.size + 1):
        if k < log_f.size and abs(log_f[k] - total / (k - a)) < tol:
            total += log_f[k]
            continue
        if k - a >= 3:  # cycles a..k-1 span tau[a]..tau[k]
            f = (k - a) / (tau[k] - tau[a])
            if runs and abs(np.log(f / runs[-1][2])) < tol and a - runs[-1][1] <= max(3, (k - runs[-1][0]) // 10):
                a = runs.pop()[0]
                f = (k - a) / (tau[k] - tau[a])
            runs.append([a, k, f])
        if k < log_f.size:
            a, total = k, log_f[k]
    freqs, starts, durations = [], [], []
    for a, b, f in runs:
        if b - a >= min_cycles:
            freqs.append(f)
            starts.append(tau[a])
            durations.append(tau[b] - tau[a])
    if not freqs:
        raise InputError(f"{source}: no dwell schedule, and no run of {min_cycles} cycles at one frequency in the "
                         f"reference; {ask}")
    sched = schedule(freqs, starts, durations, source=f"{source} (detected dwells)")
    for f, t0, d in zip(freqs, starts, durations):
        first, count = int(np.ceil(t0 * fs)), int(np.floor(d * fs))
        ph, res, _ = harmonic_fit(x[None, first:first + count], fs, f, first, 1)
        if not res[0] <= DETECT_RESIDUAL * np.abs(ph[0, 0]) / np.sqrt(2):
            raise InputError(f"{source}: no dwell schedule, and the reference near {t0:.3g} s is not one steady sine "
                             f"(detected {f:g} Hz fits it to {res[0] / (np.abs(ph[0, 0]) / np.sqrt(2)):.0%}); {ask}")
    return sched


def schedule_of(rec, dwells=None, source="recording", reference=None):
    """The dwell schedule to use: `dwells` (a schedule dict), the recording's attrs, or detected.

    Detection (:func:`detect_schedule`) runs on the `reference` channel's samples when
    neither a schedule nor the attrs are given.
    """
    if dwells is not None:
        return schedule(dwells["frequency_hz"], dwells["start_s"], dwells["duration_s"], "dwell schedule")
    if has_schedule(rec):
        return schedule(*(rec.attrs[k] for k in ATTRS), source=f"{source} (dwell attrs)")
    if reference is None:
        raise InputError(
            f"{source}: no dwell schedule for the sine-dwell FRF; give --dwells FILE.csv "
            f"(columns {','.join(CSV_COLUMNS)}) or the recording attrs {', '.join(ATTRS)}"
        )
    x = rec["accel"].sel(channel=reference).values
    return detect_schedule(x, float(rec.attrs["fs"]), source=source)


def estimate_dwell_frf(rec, reference=None, *, dwells=None, settle_fraction=None, settle_cycles=None,
                       min_cycles=MIN_CYCLES, harmonics=HARMONICS, band=None, frf_type=None):
    """Sine-dwell FRF: one line per dwell, first harmonic of each response over the reference.

    Parameters
    ----------
    rec : xarray.Dataset
        A recording (:mod:`hcdamp.ema.recording`).
    reference : str or int, optional
        One reference channel (rule of :func:`hcdamp.ema.recording.select_reference`).
    dwells : dict, optional
        Schedule (:func:`schedule`); default the recording's dwell attrs, else detected
        from the reference (:func:`detect_schedule`, refused unless every detected dwell
        is a clean sine).
    settle_fraction : float, optional
        Share of each dwell discarded as transient (default :data:`SETTLE_FRACTION`).
    settle_cycles : float, optional
        Cycles discarded instead of a fraction.
    min_cycles : int
        Whole cycles that must remain per dwell.
    harmonics : int
        Harmonics fitted (distortion measure).
    band : (float, float), optional
        Keep the dwells in this band (Hz).
    frf_type : str, optional
        As :func:`hcdamp.ema.frf.estimate_frf` (:mod:`hcdamp.ema.frftype`).

    Returns
    -------
    xarray.Dataset
        FRF schema: ``frf(frequency, response, reference)`` complex128 and
        ``coherence(frequency, response)`` (here: share of the response's AC power in
        the first harmonic, 1 for a linear noise-free system), plus per-line quality
        ``harmonic_distortion(frequency, channel)`` (√Σ_{k≥2}|X_k|² / |X_1|),
        ``residual(frequency, channel)`` (RMS left by the fit over the first
        harmonic's RMS), ``unsteady(frequency, response)`` (step 5 of the module
        docstring), ``phasor(frequency, channel)`` (X_1 in the coord ``unit``),
        ``n_cycles``, ``fit_start_s``, ``fit_duration_s`` (frequency); attrs
        ``estimator="sine-dwell"``, ``window="none"``, ``n_averages`` (fewest
        cycles), ``fs``, the units attrs of :func:`hcdamp.ema.frftype.plan` and the settling.
        Lines whose reference is not a sine at the dwell frequency are NaN (warning);
        dwells not steady within :data:`STEADY_TOLERANCE` warn.

    Raises
    ------
    InputError
        Several references, no schedule, a dwell too short or past the recording's
        end, repeated dwell frequencies, no dwell in the band.
    """
    _rec.check_recording(rec)
    fs = float(rec.attrs["fs"])
    names = [str(c) for c in rec["channel"].values]
    refs = _rec.select_reference(rec, reference)
    if len(refs) != 1:
        raise InputError(f"the sine-dwell FRF needs one reference, got {', '.join(refs)}")
    resp = [c for c in names if c not in refs]
    units = frftype.plan(rec, refs, resp, frf_type)
    sched = schedule_of(rec, dwells, "recording", reference=refs[0])
    detected = dwells is None and not has_schedule(rec)
    if settle_cycles is None and settle_fraction is None:
        settle_fraction = SETTLE_FRACTION
    if settle_fraction is not None and not (0 <= settle_fraction < 1):
        raise InputError(f"settle fraction must be in [0, 1), got {settle_fraction}")
    if settle_cycles is not None and settle_cycles < 0:
        raise InputError(f"settle cycles must be non-negative, got {settle_cycles}")
    order = np.argsort(sched["frequency_hz"], kind="stable")
    f_all = sched["frequency_hz"][order]
    keep = np.ones(f_all.size, dtype=bool) if band is None else \
        (f_all >= float(band[0]) - 1e-9) & (f_all <= float(band[1]) + 1e-9)
    if not keep.any():
        raise InputError(f"no dwell frequency inside the band {band[0]:g}-{band[1]:g} Hz "
                         f"(dwells {f_all.min():g}-{f_all.max():g} Hz)")
    order = order[keep]
    freqs = sched["frequency_hz"][order]
    if np.any(np.diff(freqs) <= 0):
        dup = freqs[1:][np.diff(freqs) <= 0][0]
        raise InputError(f"dwell frequency {dup:g} Hz repeats; estimate each pass (up, down) separately "
                         f"with its own --dwells file")
    n_t = rec.sizes["time"]
    check_schedule({k: v[order] for k, v in sched.items()}, fs, n_t, settle_fraction, settle_cycles, min_cycles,
                   "recording dwell schedule" if dwells is None else "dwell schedule")
    ref_i, resp_i = names.index(refs[0]), [names.index(c) for c in resp]
    scale = units["scale"][:, None]
    n_f, n_c = freqs.size, len(names)
    phasor = np.empty((n_f, n_c), dtype=complex)
    distortion, residual, coherence_all = (np.empty((n_f, n_c)) for _ in range(3))
    cycles, t0, dur = np.empty(n_f, dtype=np.int64), np.empty(n_f), np.empty(n_f)
    unsteady = np.empty((n_f, len(resp)))
    for line, k in enumerate(order):
        f = sched["frequency_hz"][k]
        first, count, cycles[line] = fit_window(fs, f, sched["start_s"][k], sched["duration_s"][k],
                                                settle_fraction, settle_cycles, min_cycles)
        x = rec["accel"].isel(time=slice(first, first + count)).values.astype(np.float64) * scale
        _rec.check_finite(x, names, f"dwell at {f:g} Hz")
        ph, res_rms, ac_rms = harmonic_fit(x, fs, f, first, harmonics)
        half = int(round(cycles[line] // 2 / f * fs))
        early, late = harmonic_fit(x[:, :half], fs, f, first, 1)[0][:, 0], \
            harmonic_fit(x[:, half:], fs, f, first + half, 1)[0][:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            unsteady[line] = np.abs(late[resp_i] / late[ref_i]) / np.abs(early[resp_i] / early[ref_i]) - 1
        amp = np.abs(ph[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            distortion[line] = np.sqrt(np.sum(np.abs(ph[:, 1:]) ** 2, axis=1)) / amp
            residual[line] = res_rms / (amp / np.sqrt(2))
            coherence_all[line] = np.minimum(1.0, (amp**2 / 2) / ac_rms**2)
        phasor[line] = ph[:, 0]
        t0[line], dur[line] = first / fs, count / fs
    bad = ~(residual[:, ref_i] <= REFERENCE_RESIDUAL)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = phasor[:, resp_i] / phasor[:, [ref_i]]
    h = h * frftype.type_factor(freqs, units["frf_type"])[:, None]
    if bad.any():
        h[bad] = np.nan
        warnings.warn(f"reference {refs[0]} is not a sine at the dwell frequency at "
                      f"{', '.join(f'{v:g}' for v in freqs[bad])} Hz (fit residual > {REFERENCE_RESIDUAL:g} of "
                      f"its first harmonic): FRF is NaN there; check the dwell schedule", RuntimeWarning, stacklevel=2)
    shaky = np.abs(np.where(bad[:, None], 0.0, unsteady)) > STEADY_TOLERANCE
    if shaky.any():
        k, i = np.unravel_index(int(np.argmax(np.where(shaky, np.abs(unsteady), -1))), shaky.shape)
        warnings.warn(f"sine dwell not steady at {int(shaky.any(axis=1).sum())} of {n_f} dwells: |FRF| of {resp[i]} "
                      f"changes {100 * unsteady[k, i]:+.1f}% between the halves of the fitted cycles at {freqs[k]:g} Hz "
                      f"(> {100 * STEADY_TOLERANCE:g}%); lengthen the dwells or discard more of each "
                      f"(--settle-fraction)", RuntimeWarning, stacklevel=2)
    data_vars = {
        "harmonic_distortion": (("frequency", "channel"), distortion,
                                {"units": "1", "long_name": f"harmonics 2..{harmonics} over the first"}),
        "residual": (("frequency", "channel"), residual,
                     {"units": "1", "long_name": "RMS left by the harmonic fit over the first harmonic's RMS"}),
        "phasor": (("frequency", "channel"), phasor,
                   {"units": "see coord unit", "long_name": "first-harmonic complex amplitude (peak)"}),
        "unsteady": (("frequency", "response"), unsteady,
                     {"units": "1", "long_name": "|FRF| of the second half of the fitted cycles over the first, - 1"}),
        "n_cycles": ("frequency", cycles, {"long_name": "whole cycles fitted"}),
        "fit_start_s": ("frequency", t0, {"units": "s"}),
        "fit_duration_s": ("frequency", dur, {"units": "s"}),
    }
    ds = make_frf(
        h[:, :, None], freqs, resp, refs, function=units["attrs"]["function"], units=units["attrs"]["units"],
        estimator="sine-dwell", coherence=coherence_all[:, resp_i], fs=fs, window="none",
        n_averages=int(cycles.min()), excitation=str(rec.attrs.get("excitation", "")),
        response_coords={k: (rec[k].values[resp_i], dict(rec[k].attrs)) for k in ("x", "y", "direction", "node")
                         if k in rec.coords},
        reference_coords={f"reference_{k}": rec[k].values[[ref_i]] for k in ("direction", "node")
                          if k in rec.coords},
        coords={"channel": ("channel", np.asarray(names, dtype=object)), **frftype.unit_coords(units)},
        data_vars=data_vars, source="sine-dwell FRF",
        attrs={
            "settle_fraction": float(settle_fraction) if settle_cycles is None else float("nan"),
            "settle_cycles": float(settle_cycles) if settle_cycles is not None else float("nan"),
            "harmonics": int(harmonics),
            "dwell_schedule": "detected from the reference's zero crossings" if detected else
            ("given" if dwells is not None else "recording attrs"),
            **{k: v for k, v in units["attrs"].items() if k not in ("function", "units")},
        })
    ds["coherence"].attrs["long_name"] = "share of the response's AC power in the first harmonic"
    return ds
