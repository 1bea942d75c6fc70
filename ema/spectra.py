"""Windows, FFT plans and streamed Welch segments.

The recording is read one block of segments at a time (:data:`BLOCK_BYTES`), so that
memory stays bounded whatever its length; the segments of a block are shared among
threads, each transforming a few segments of one channel at a time in a cache-sized
buffer (:data:`FFT_BYTES`) and accumulating the cross spectra with the references at
once (:func:`welch_sums`).

FFTs use pyfftw when it imports (one single-threaded plan per thread, planned once
per shape, wisdom cached in the user's cache folder, see :func:`wisdom_path`) and
``scipy.fft`` otherwise.
"""

import os
import threading
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numba
import numpy as np
import scipy.fft
import scipy.signal

from hcdamp.data.errors import InputError

try:
    import pyfftw
except ImportError:
    pyfftw = None

#: Default bytes (counted as float64) of the samples of all channels read per block.
BLOCK_BYTES = 32 * 2**20

#: Bytes of float64 samples per thread's FFT buffer (at least one segment of one channel):
#: small enough that the windowed segments, their spectra, the references' spectra and one
#: channel's accumulators stay in the core's cache until accumulated.
FFT_BYTES = 256 * 2**10

#: Relative ripple of the summed squared windows above which an overlap is flagged.
RIPPLE_TOLERANCE = 0.01

_PLANS = {}
_POOLS = {}
_LOCK = threading.Lock()


def get_window(name, nperseg):
    """Return a periodic (DFT-even) window of length `nperseg`.

    Parameters
    ----------
    name : str or array_like
        Any window name :func:`scipy.signal.get_window` knows without extra
        parameters ("hann", "hamming", "blackman", "flattop", "boxcar", ...), or the
        window's samples (e.g. ``numpy.hanning(n)``, the symmetric Hann other tools use).
    nperseg : int

    Raises
    ------
    InputError
        Unknown window name, or window samples of the wrong length.
    """
    if not isinstance(name, str):
        w = np.asarray(name, dtype=np.float64)
        if w.shape != (int(nperseg),) or not np.all(np.isfinite(w)) or w.sum() <= 0:
            raise InputError(f"window samples must be {nperseg} finite values with a positive sum")
        return w
    try:
        return scipy.signal.get_window(str(name).lower(), int(nperseg), fftbins=True).astype(np.float64)
    except (ValueError, TypeError) as exc:
        raise InputError(f"unknown window {name!r} ({exc})") from None


def window_corrections(window):
    """Amplitude and energy corrections and noise bandwidth of a window.

    Parameters
    ----------
    window : ndarray
        Window samples.

    Returns
    -------
    dict
        ``amplitude`` = N / Σw (multiply a windowed spectrum by it to read sine
        amplitudes; 2 for Hann), ``energy`` = √(N / Σw²) (for broadband RMS;
        √(8/3) for Hann), ``enbw_bins`` = N Σw² / (Σw)² (1.5 for Hann).
    """
    n = window.size
    s1, s2 = window.sum(), np.dot(window, window)
    return {"amplitude": n / s1, "energy": np.sqrt(n / s2), "enbw_bins": n * s2 / s1**2}


def overlap_ripple(window, step):
    """Relative peak-to-peak ripple of Σ_k w²(t − k·step) over one step.

    A Welch estimate weights each instant of the record by this sum; where it is not
    constant a transient event (a sweep crossing a resonance) is weighted by where it
    falls between segments.  Hann: 67% at 50% overlap, 0 at 2/3 and 3/4.
    """
    n = window.size
    total = np.zeros(step)
    w2 = window**2
    for start in range(0, n, step):
        part = w2[start:start + step]
        total[: part.size] += part
    return float((total.max() - total.min()) / total.mean())


def segment_layout(n_samples, fs, resolution, overlap):
    """Welch segment length, step and count.

    Parameters
    ----------
    n_samples : int
        Samples per channel.
    fs : float
        Sampling rate (Hz).
    resolution : float
        Requested line spacing Δf (Hz); nperseg = round(fs/Δf).
    overlap : float
        Overlap fraction in [0, 1).

    Returns
    -------
    nperseg, step, n_segments : int

    Raises
    ------
    InputError
        Impossible resolution or overlap, or a recording shorter than one segment.
    """
    if not (np.isfinite(resolution) and resolution > 0):
        raise InputError(f"resolution must be a positive frequency step in Hz, got {resolution}")
    if not (0 <= overlap < 1):
        raise InputError(f"overlap must be a fraction in [0, 1), got {overlap}")
    nperseg = int(round(fs / resolution))
    if nperseg < 8:
        raise InputError(f"resolution {resolution} Hz is too coarse for fs = {fs:g} Hz (under 8 samples per segment)")
    noverlap = int(round(overlap * nperseg))
    step = nperseg - noverlap
    if step < 1:
        raise InputError(f"overlap {overlap} leaves no step between segments of {nperseg} samples")
    if n_samples < nperseg:
        raise InputError(
            f"recording of {n_samples / fs:.3g} s is shorter than one segment of {nperseg / fs:.3g} s "
            f"needed for {resolution} Hz resolution"
        )
    return nperseg, step, 1 + (n_samples - nperseg) // step


def check_overlap(window, step, name, overlap):
    """Warn when an overlap leaves the summed squared windows rippling (swept-peak bias)."""
    ripple = overlap_ripple(window, step)
    if ripple > RIPPLE_TOLERANCE:
        warnings.warn(
            f"{name} window at {overlap:.3g} overlap weights time unevenly ({ripple:.0%} ripple of the "
            f"summed squared windows): swept resonance peaks are biased by where the crossing falls; "
            f"use overlap 1 - 1/N with N >= 3 (2/3 for Hann)",
            stacklevel=3,
        )
    return ripple


def cache_dir():
    """User cache folder of hcdamp ($HCDAMP_CACHE_DIR, else $XDG_CACHE_HOME/hcdamp, else ~/.cache/hcdamp)."""
    root = os.environ.get("HCDAMP_CACHE_DIR")
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "hcdamp"


def wisdom_path():
    """File where FFTW wisdom is kept between runs."""
    return cache_dir() / "fftw_wisdom.txt"


def _load_wisdom():
    try:
        parts = wisdom_path().read_bytes().split(b"\n\x00\n")
        if len(parts) == 3:
            pyfftw.import_wisdom(tuple(parts))
    except OSError:
        pass


def _save_wisdom():
    try:
        path = wisdom_path()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(b"\n\x00\n".join(pyfftw.export_wisdom()))
        os.replace(tmp, path)
    except OSError:
        pass  # an unwritable cache only costs planning time


class RealFFT:
    """A planned real-to-complex FFT along the last axis of a fixed-shape float64 block.

    Parameters
    ----------
    shape : tuple of int
        Shape of the input block; the transform runs along the last axis.
    threads : int
        FFT threads (default 1: :func:`welch_sums` runs one plan per thread).
    effort : str
        FFTW planner effort ("FFTW_ESTIMATE", "FFTW_MEASURE", ...).

    Attributes
    ----------
    input : ndarray
        Aligned float64 array to fill before calling.
    backend : str
        "pyfftw" or "scipy".
    """

    def __init__(self, shape, threads=1, effort="FFTW_MEASURE"):
        self.threads = int(threads)
        self.shape = tuple(shape)
        out_shape = self.shape[:-1] + (self.shape[-1] // 2 + 1,)
        if pyfftw is not None:
            self.backend = "pyfftw"
            self.input = pyfftw.empty_aligned(self.shape, dtype="float64")
            self.output = pyfftw.empty_aligned(out_shape, dtype="complex128")
            _load_wisdom()
            self._fft = pyfftw.FFTW(self.input, self.output, axes=(-1,), threads=self.threads,
                                    flags=(effort, "FFTW_DESTROY_INPUT"))
            _save_wisdom()
        else:
            self.backend = "scipy"
            self.input = np.empty(self.shape)
            self._fft = None

    def __call__(self):
        """Transform :attr:`input` (destroyed) and return the complex spectrum (a reused buffer).

        The GIL is released during the transform (pyfftw and scipy.fft both do).
        """
        if self._fft is not None:
            self._fft.execute()
            return self.output
        return scipy.fft.rfft(self.input, axis=-1, workers=self.threads)

    @classmethod
    def cached(cls, shape, threads=1, slot=0):
        """Return a plan for `shape`, planning it only the first time in this process.

        Plans of different `slot` have their own buffers (one slot per thread).
        """
        key = (tuple(shape), threads, slot, pyfftw is None)
        if key not in _PLANS:
            _PLANS[key] = cls(shape, threads)
        return _PLANS[key]


def welch_sums(read, scale, window, step, n_segments, lines, channels, refs, *,
               per_segment=False, block_segments=None, threads=None):
    """Sums over Welch segments of the cross spectra with the references and the auto spectra.

    Parameters
    ----------
    read : callable
        ``read(start, stop)`` returns samples ``[start, stop)`` of every channel,
        shape (channel, stop - start), any float dtype.  Called once per block, in
        the calling thread.
    scale : ndarray, shape (channel,)
        Factor applied to each channel (unit conversion).
    window : ndarray, shape (nperseg,)
    step : int
        Samples between segment starts.
    n_segments : int
    lines : slice
        Frequency lines kept.
    channels : sequence of str
        Names, for the NaN/inf message.
    refs : int64 array, shape (reference,)
        Channel indices of the references.
    per_segment : bool
        Return the terms of every segment instead of their sums.
    block_segments : int, optional
        Segments per block read (default: as many as fit in :data:`BLOCK_BYTES`).
    threads : int, optional
        Worker threads (default: all cores).

    Returns
    -------
    cross : complex128 array, shape (channel, reference, line)
        Σ_s conj(X_r) X_c (convention of ``scipy.signal.csd(x=reference, y=channel)``);
        shape (segment, channel, reference, line) with `per_segment`.
    auto : float64 array, shape (channel, line)
        Σ_s |X_c|²; shape (segment, channel, line) with `per_segment`.

    Raises
    ------
    InputError
        NaN or infinite samples inside a segment (naming the channels); samples after
        the last segment are not read.

    Notes
    -----
    The segments of a block are shared among the threads.  Each thread takes a few
    segments (:data:`FFT_BYTES` of one channel) and, channel after channel (references
    first), detrends them by their mean and windows them into its buffer, transforms
    them with its own single-threaded plan and accumulates them against the kept
    reference spectra at once: buffers, spectra and one channel's accumulators stay in
    the core's cache, and nothing of size segments × channels × nperseg is stored.
    The next block is read while the threads work on the current one.  Mean, then
    window, as ``scipy.signal.csd`` does with ``detrend="constant"``.  Concurrent calls
    (from several threads of the caller) run one after the other.
    """
    n_ch = len(scale)
    nperseg = window.size
    if block_segments is None:
        block_segments = max(1, (BLOCK_BYTES // (8 * n_ch) - nperseg) // step + 1)
    block_segments = max(1, int(block_segments))
    n_workers = max(1, min(int(threads or os.cpu_count() or 1), n_segments))
    fft_segments = max(1, min(FFT_BYTES // (8 * nperseg), -(-min(block_segments, n_segments) // n_workers)))
    n_line = len(range(nperseg // 2 + 1)[lines])
    shape = (n_segments,) if per_segment else (n_workers,)
    cross = np.zeros(shape + (n_ch, len(refs), n_line), dtype=np.complex128)
    auto = np.zeros(shape + (n_ch, n_line))
    def read_block(first):
        count = min(block_segments, n_segments - first)
        start = first * step
        raw = np.asarray(read(start, start + (count - 1) * step + nperseg))
        if raw.dtype not in (np.float32, np.float64):
            raw = raw.astype(np.float64)
        return first, count, raw

    with _LOCK:  # the cached plans and their buffers serve one call at a time
        workers = [_SegmentWorker(RealFFT.cached((fft_segments, nperseg), slot=w), window, step,
                                  np.asarray(scale, dtype=np.float64), lines, np.asarray(refs, dtype=np.int64))
                   for w in range(n_workers)]

        pool = _pool(n_workers)
        block = read_block(0)
        while block is not None:
            first, count, raw = block
            share = -(-count // n_workers)
            jobs = []
            for w, worker in enumerate(workers):
                lo, hi = w * share, min(count, (w + 1) * share)
                if lo < hi:
                    slot = slice(first + lo, first + hi) if per_segment else w
                    args = (raw, lo, hi, cross[slot], auto[slot], per_segment)
                    jobs.append(pool.submit(worker, *args) if pool else worker(*args))
            following = first + count
            block = read_block(following) if following < n_segments else None
            if pool:
                for job in jobs:
                    job.result()
            bad = ~np.logical_and.reduce([worker.finite for worker in workers])
            if bad.any():
                names = [str(c) for c, b in zip(channels, bad) if b]
                raise InputError(f"NaN or infinite samples in channel(s) {', '.join(names)}")
    if per_segment:
        return cross, auto
    return cross.sum(axis=0), auto.sum(axis=0)


def _pool(n_workers):
    """A thread pool of `n_workers` kept for the process (None for one: work in the caller's thread)."""
    if n_workers == 1:
        return None
    if n_workers not in _POOLS:
        _POOLS[n_workers] = ThreadPoolExecutor(n_workers, thread_name_prefix="hcdamp-welch")
    return _POOLS[n_workers]


class _SegmentWorker:
    """Detrend, window, transform and accumulate segments, with one thread's plan and buffers."""

    def __init__(self, plan, window, step, scale, lines, refs):
        self.plan, self.window, self.step, self.scale = plan, window, step, scale
        self.lines, self.refs = lines, refs
        self.others = np.setdiff1d(np.arange(scale.size), refs)
        n_line = len(range(plan.shape[-1] // 2 + 1)[lines])
        self.ref_spec = np.empty((refs.size, plan.shape[0], n_line), dtype=np.complex128)
        self.finite = np.ones(scale.size, dtype=np.bool_)

    def _spectra(self, raw, c, first, count):
        """Spectra of segments ``first:first + count`` of channel `c` (a reused buffer)."""
        self.finite[c] &= window_segments(raw[c], first, self.step, count, self.window, self.scale[c],
                                          self.plan.input)
        return self.plan()[:count, self.lines]

    def __call__(self, raw, lo, hi, cross, auto, per_segment):
        """Add the terms of segments ``lo:hi`` of `raw` to `cross` and `auto` (or, `per_segment`,
        store them in ``cross[s - lo]`` and ``auto[s - lo]``)."""
        for first in range(lo, hi, self.plan.shape[0]):
            count = min(self.plan.shape[0], hi - first)
            refs = self.ref_spec[:, :count]
            for r, c in enumerate(self.refs):
                refs[r] = self._spectra(raw, c, first, count)
            for r, c in enumerate(self.refs):
                self._add(refs[r], refs, cross, auto, c, first - lo, per_segment)
            for c in self.others:
                self._add(self._spectra(raw, c, first, count), refs, cross, auto, c, first - lo, per_segment)

    @staticmethod
    def _add(spec, refs, cross, auto, c, offset, per_segment):
        if per_segment:
            for s in range(spec.shape[0]):
                accumulate_cross(spec[s:s + 1], refs[:, s:s + 1], cross[offset + s, c], auto[offset + s, c])
        else:
            accumulate_cross(spec, refs, cross[c], auto[c])


def psd_scale(window, fs):
    """Factor turning Σ|X|² of one segment into a one-sided density (units²/Hz), DC excluded."""
    return 2.0 / (fs * np.sum(window * window))  # not np.dot: a threaded BLAS call costs ms here


# --- numba kernels -----------------------------------------------------------------------------

def accumulate_cross(spec, refs, cross, auto):
    """Add Σ_s conj(R[r, s]) X[s] to ``cross[r]`` and Σ_s |X[s]|² to `auto`, for one channel.

    Parameters
    ----------
    spec : complex128 array, shape (segment, line)
        Spectra X of one channel; last axis contiguous.
    refs : complex128 array, shape (reference, segment, line)
        Spectra R of the references for the same segments; last axis contiguous.
    cross : complex128 array, shape (reference, line)
        Updated in place (convention of ``scipy.signal.csd(x=reference, y=channel)``).
    auto : float64 array, shape (line,)
        Updated in place.
    """
    _accumulate_cross(spec.view(np.float64), refs.view(np.float64), cross.view(np.float64), auto)


@numba.njit(nogil=True, fastmath=True, cache=True)
def _accumulate_cross(y, x, cross, auto):
    """:func:`accumulate_cross` on interleaved (re, im) float64 views, which vectorise."""
    n_seg, n2 = y.shape
    for s in range(n_seg):
        ys = y[s]
        for k in range(n2 // 2):
            auto[k] += ys[2 * k] * ys[2 * k] + ys[2 * k + 1] * ys[2 * k + 1]
        for r in range(x.shape[0]):
            xs = x[r, s]
            cr = cross[r]
            for k in range(n2 // 2):
                cr[2 * k] += xs[2 * k] * ys[2 * k] + xs[2 * k + 1] * ys[2 * k + 1]
                cr[2 * k + 1] += xs[2 * k] * ys[2 * k + 1] - xs[2 * k + 1] * ys[2 * k]


# reassociation lets the mean vectorise; no "nnan"/"ninf", so the finiteness test stays
@numba.njit(nogil=True, fastmath={"reassoc", "contract"}, cache=True)
def window_segments(raw, first, step, count, window, scale, out):
    """Cut, scale, detrend (by the mean) and window segments of one channel.

    Parameters
    ----------
    raw : float32 or float64 array, shape (time,)
        Samples of the block.
    first, step, count : int
        First segment (counted from the block's start), samples between segment
        starts, segments to cut.
    window : float64 array, shape (nperseg,)
    scale : float
        Unit factor.
    out : float64 array, shape (block_segments, nperseg)
        ``out[s] = (v - mean(v)) * window`` with ``v = scale * raw[(first + s)*step:][:nperseg]``;
        rows ``count:`` are zeroed.

    Returns
    -------
    bool
        False if a segment holds a NaN or infinite sample.
    """
    n_block, n = out.shape
    finite = True
    for s in range(n_block):
        o = out[s]
        if s >= count:
            o[:] = 0.0
            continue
        seg = raw[(first + s) * step:(first + s) * step + n]
        total = 0.0
        for k in range(n):
            total += seg[k]
        mean = total / n
        for k in range(n):
            o[k] = (seg[k] - mean) * scale * window[k]
        finite &= np.isfinite(total)
    return finite
