"""Windows, FFT plans and streamed Welch segments.

The spectra of all channels are computed together, one block of segments at a time,
so that memory stays bounded whatever the recording's length: a block holds
``block_segments × channels × nperseg`` float64 samples (64 MB by default).

FFTs use pyfftw when it imports (planned once per block shape, threads, wisdom
cached in the user's cache folder, see :func:`wisdom_path`) and ``scipy.fft``
otherwise.
"""

import os
import warnings
from pathlib import Path

import numba
import numpy as np
import scipy.fft
import scipy.signal

from data.errors import InputError

try:
    import pyfftw
except ImportError:
    pyfftw = None

#: Default bytes of float64 samples per block of segments.
BLOCK_BYTES = 64 * 2**20

#: Relative ripple of the summed squared windows above which an overlap is flagged.
RIPPLE_TOLERANCE = 0.01

_PLANS = {}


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
    threads : int, optional
        FFT threads (default: all cores).
    effort : str
        FFTW planner effort ("FFTW_ESTIMATE", "FFTW_MEASURE", ...).

    Attributes
    ----------
    input : ndarray
        Aligned float64 array to fill before calling.
    backend : str
        "pyfftw" or "scipy".
    """

    def __init__(self, shape, threads=None, effort="FFTW_MEASURE"):
        self.threads = threads or os.cpu_count() or 1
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
        """Transform :attr:`input` (destroyed) and return the complex spectrum (a reused buffer)."""
        if self._fft is not None:
            return self._fft()
        return scipy.fft.rfft(self.input, axis=-1, workers=self.threads)

    @classmethod
    def cached(cls, shape, threads=None):
        """Return a plan for `shape`, planning it only the first time in this process."""
        key = (tuple(shape), threads, pyfftw is None)
        if key not in _PLANS:
            _PLANS[key] = cls(shape, threads)
        return _PLANS[key]


def iter_spectra(read, scale, window, step, n_segments, lines, channels,
                 block_segments=None, threads=None):
    """Yield windowed, mean-removed spectra of all channels, one block of segments at a time.

    Parameters
    ----------
    read : callable
        ``read(start, stop)`` returns samples ``[start, stop)`` of every channel,
        shape (channel, stop - start), any float dtype.  Called once per block.
    scale : ndarray, shape (channel,)
        Factor applied to each channel (unit conversion).
    window : ndarray, shape (nperseg,)
    step : int
        Samples between segment starts.
    n_segments : int
    lines : slice
        Frequency lines to keep.
    channels : sequence of str
        Names, for the NaN/inf message.
    block_segments : int, optional
        Segments per block (default: as many as fit in :data:`BLOCK_BYTES`).
    threads : int, optional
        FFT threads.

    Yields
    ------
    ndarray, shape (segments_in_block, channel, line)
        Complex spectra (the same buffer is reused between blocks: copy to keep).

    Raises
    ------
    InputError
        NaN or infinite samples inside a segment (naming the channels); samples after
        the last segment are not read.

    Notes
    -----
    Each segment is detrended by its mean before windowing, as ``scipy.signal.csd``
    does with ``detrend="constant"``; this is applied in the frequency domain as
    X − mean · W with W the window's spectrum (exact, and cheaper than a second pass).
    """
    n_ch = len(scale)
    nperseg = window.size
    if block_segments is None:
        block_segments = max(1, BLOCK_BYTES // (8 * n_ch * nperseg))
    # equal blocks (the last one pads at most n_blocks - 1 empty segments through the FFT)
    n_blocks = -(-n_segments // max(1, int(block_segments)))
    block_segments = -(-n_segments // n_blocks)
    plan = RealFFT.cached((block_segments, n_ch, nperseg), threads)
    w_spec = scipy.fft.rfft(window)[lines]
    leak = np.flatnonzero(np.abs(w_spec) > 1e-12 * window.sum())  # lines where a mean leaks (Hann: 0, 1)
    w_leak = w_spec[leak]
    scale = np.asarray(scale, dtype=np.float64)
    sums = np.empty((block_segments, n_ch))
    finite = np.empty(n_ch, dtype=np.bool_)
    for first in range(0, n_segments, block_segments):
        count = min(block_segments, n_segments - first)
        start = first * step
        raw = np.asarray(read(start, start + (count - 1) * step + nperseg))
        if raw.dtype not in (np.float32, np.float64):
            raw = raw.astype(np.float64)
        window_segments(raw, step, count, window, scale, plan.input, sums, finite)
        if not finite.all():
            names = [str(c) for c, ok in zip(channels, finite) if not ok]
            raise InputError(f"NaN or infinite samples in channel(s) {', '.join(names)}")
        spec = plan()[:count, :, lines]
        if leak.size:  # mean removal in the frequency domain: X - mean * W
            spec[:, :, leak] -= (sums[:count] / nperseg)[:, :, None] * w_leak
        yield spec


def psd_scale(window, fs):
    """Factor turning Σ|X|² of one segment into a one-sided density (units²/Hz), DC excluded."""
    return 2.0 / (fs * np.dot(window, window))


# --- numba kernels -----------------------------------------------------------------------------

def accumulate_cross(spec, refs, cross, auto):
    """Add Σ_s conj(X[s, refs[r]]) X[s, c] to ``cross[c, r]`` and Σ_s |X[s, c]|² to ``auto[c]``.

    Parameters
    ----------
    spec : complex128 array, shape (segment, channel, line)
        Last axis contiguous.
    refs : int64 array, shape (reference,)
        Channel indices of the references.
    cross : complex128 array, shape (channel, reference, line)
        Updated in place (convention of ``scipy.signal.csd(x=reference, y=channel)``).
    auto : float64 array, shape (channel, line)
        Updated in place.
    """
    _accumulate_cross(spec.view(np.float64), refs, cross.view(np.float64), auto)


@numba.njit(parallel=True, fastmath=True, cache=True)
def _accumulate_cross(spec, refs, cross, auto):
    """:func:`accumulate_cross` on interleaved (re, im) float64 views, which vectorise."""
    n_seg, n_ch, n2 = spec.shape
    n_line = n2 // 2
    for c in numba.prange(n_ch):
        for s in range(n_seg):
            y = spec[s, c]
            a = auto[c]
            for k in range(n_line):
                a[k] += y[2 * k] * y[2 * k] + y[2 * k + 1] * y[2 * k + 1]
            for r in range(refs.size):
                x = spec[s, refs[r]]
                cr = cross[c, r]
                for k in range(n_line):
                    cr[2 * k] += x[2 * k] * y[2 * k] + x[2 * k + 1] * y[2 * k + 1]
                    cr[2 * k + 1] += x[2 * k] * y[2 * k + 1] - x[2 * k + 1] * y[2 * k]


@numba.njit(parallel=True, cache=True)
def window_segments(raw, step, count, window, scale, out, sums, finite):
    """Cut, scale and window segments in one pass; also segment sums and a finiteness flag.

    Parameters
    ----------
    raw : float32 or float64 array, shape (channel, time)
        Samples of the block.
    step, count : int
        Samples between segment starts; segments in the block.
    window : float64 array, shape (nperseg,)
    scale : float64 array, shape (channel,)
        Unit factors.
    out : float64 array, shape (block_segments, channel, nperseg)
        ``out[s, c] = scale[c] * raw[c, s*step : s*step + nperseg] * window``; rows
        ``count:`` are zeroed.
    sums : float64 array, shape (block_segments, channel)
        Sum of each scaled (unwindowed) segment.
    finite : bool array, shape (channel,)
        False where a channel has a NaN or infinite sample in the block.
    """
    n_block, n_ch, n = out.shape
    for c in range(n_ch):
        finite[c] = True
    for job in numba.prange(n_block * n_ch):
        s = job // n_ch
        c = job % n_ch
        if s >= count:
            for k in range(n):
                out[s, c, k] = 0.0
            sums[s, c] = 0.0
            continue
        f = scale[c]
        base = s * step
        total = 0.0
        for k in range(n):
            v = raw[c, base + k] * f
            total += v
            out[s, c, k] = v * window[k]
        sums[s, c] = total
        if not np.isfinite(total):
            finite[c] = False
