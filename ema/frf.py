"""FRF estimation: H1, H2, Hv and coherence by Welch averaging.

For base (shaker) excitation measured by a reference accelerometer the FRF of an
accelerometer is a transmissibility (attrs ``function="transmissibility"``, units
``"g/g"``; all channels converted to g).  With a force reference (impact hammer,
shaker force gauge) it is an accelerance, mobility or receptance in SI units
(:mod:`hcdamp.ema.frftype`, which also records the unit conversions in the attrs).  The
channels are streamed in blocks of segments (:mod:`hcdamp.ema.spectra`) and reduced to
averaged cross spectra with the references; the estimators are then cheap functions
of those spectra (:func:`frf_from_spectra`), so H1, H2 and Hv of one recording cost
one pass.  A recording that carries a sine-dwell schedule is estimated per dwell
instead (:mod:`hcdamp.ema.dwell`).

Conventions (those of ``scipy.signal.csd(x, y)``, x = reference, y = response):
``cross[f, c, r] = E[conj(X_r) X_c]``, densities one-sided in unit²/Hz.

- H1 = S_xx⁻¹ S_xy (least squares with noise on the responses; several references),
- H2 = S_yy / S_yx (noise on the reference; one reference only),
- Hv = total least squares (eigenvector of the smallest eigenvalue of the
  [x; y] cross-spectral matrix; several references),
- coherence = multiple coherence of each response with all references
  (ordinary coherence |S_xy|²/(S_xx S_yy) for one reference).
"""

import warnings

import numpy as np
import scipy.fft
import xarray as xr

from hcdamp.data.datasets import frf as _contract
from hcdamp.data.datasets.frf import check_frf  # noqa: F401  (re-exported: the contract's validator)
from hcdamp.data.errors import InputError
from hcdamp.data.memory import check_memory
from hcdamp.ema import dwell as _dwell
from hcdamp.ema import frftype
from hcdamp.ema import recording as _rec
from hcdamp.ema import spectra

SCHEMA = _contract.SCHEMA
SCHEMA_VERSION = _contract.SCHEMA_VERSION
ESTIMATORS = _contract.WELCH

#: Condition number of the reference cross-spectral matrix above which H1/Hv warn.
REFERENCE_CONDITION = 1e8


def _lines(nperseg, fs, band):
    """Slice of rfft lines inside `band` (Hz); InputError if the band exceeds Nyquist."""
    freqs = scipy.fft.rfftfreq(nperseg, 1.0 / fs)
    if band is None:
        return slice(0, freqs.size), freqs
    fmin, fmax = (float(b) for b in band)
    if not (0 <= fmin < fmax):
        raise InputError(f"band must satisfy 0 <= FMIN < FMAX, got {fmin:g} {fmax:g}")
    if fmax > fs / 2:
        raise InputError(
            f"sampling rate {fs:g} Hz is too low for the band up to {fmax:g} Hz "
            f"(Nyquist {fs / 2:g} Hz; needs fs > {2 * fmax:g} Hz)"
        )
    lo = int(np.searchsorted(freqs, fmin - 1e-9 * fs))
    hi = int(np.searchsorted(freqs, fmax + 1e-9 * fs, side="right"))
    return slice(lo, hi), freqs[lo:hi]


def _density(freqs, nperseg, fs, window):
    """One-sided density factor per line (DC and Nyquist not doubled)."""
    factor = np.full(freqs.size, spectra.psd_scale(window, fs))
    edge = (freqs == 0) | ((nperseg % 2 == 0) & np.isclose(freqs, fs / 2))
    factor[edge] /= 2
    return factor


def estimate_frf(rec, reference=None, *, resolution=0.5, window="hann", overlap=2 / 3, estimator="H1",
                 band=None, keep_segments=False, block_segments=None, threads=None, frf_type=None,
                 dwells=None, settle_fraction=None, settle_cycles=None, method=None):
    """Estimate FRFs of every response channel to the reference(s).

    The one front function: Welch averaging (H1, H2, Hv) for random, sweep and impact
    recordings, or per-dwell first harmonics (:func:`hcdamp.ema.dwell.estimate_dwell_frf`) when
    the recording carries a dwell schedule (attrs ``dwell_frequencies_hz``, ...), when
    `dwells` is given, or when ``method="sine-dwell"``.

    Parameters
    ----------
    rec : xarray.Dataset
        A recording (:mod:`hcdamp.ema.recording`), in memory or lazily opened.
    reference : str, int or sequence, optional
        Reference channel name(s) or node(s); default rule in
        :func:`hcdamp.ema.recording.select_reference`.
    resolution : float
        Line spacing Δf (Hz); nperseg = round(fs/Δf).  Default 0.5 Hz.
    window : str or array_like
        Window name or samples (:func:`hcdamp.ema.spectra.get_window`).  Default "hann".
    overlap : float
        Segment overlap fraction.  Default 2/3; overlaps whose summed squared windows
        ripple (50% with Hann) warn, because they bias swept peaks.
    estimator : {"H1", "H2", "Hv"}
        Estimator stored as ``frf``; the others follow from :func:`frf_from_spectra`.
    band : (float, float), optional
        Frequency band (Hz) kept; default 0 to fs/2.
    keep_segments : bool
        Also keep per-segment spectra ``segment_cross(segment, frequency, channel,
        reference)`` and ``segment_auto(segment, frequency, channel)`` (densities of
        each segment) for bootstrap intervals (:func:`frf_from_segments`).  Memory:
        segments × lines × channels × (16·references + 8) bytes.
    block_segments : int, optional
        Segments per block read from `rec` (default: 32 MB of samples).
    threads : int, optional
        Threads sharing the segments (default all cores).
    frf_type : {"transmissibility", "accelerance", "mobility", "receptance"}, optional
        Default transmissibility (g/g) for an acceleration reference, accelerance
        ((m/s²)/N) for a force reference (:mod:`hcdamp.ema.frftype`).
    dwells : mapping, optional
        Sine-dwell schedule (``frequency_hz``, ``start_s``, ``duration_s``, as
        :func:`hcdamp.ema.dwell.schedule` or :func:`hcdamp.ema.dwell.read_schedule_csv` return);
        selects the dwell estimator.
    settle_fraction, settle_cycles : float, optional
        Sine dwell: transient discarded at the start of each dwell, as a share of the
        dwell (default 0.5) or in cycles (:func:`hcdamp.ema.dwell.estimate_dwell_frf`).
    method : {"welch", "sine-dwell"}, optional
        Force one estimator (default: sine-dwell when a schedule is known, else Welch).

    Returns
    -------
    xarray.Dataset
        ``frf(frequency, response, reference)`` complex128, ``coherence(frequency,
        response)``, ``cross(frequency, channel, reference)`` and ``psd(frequency,
        channel)`` (unit²/Hz); attrs schema, estimator, window, nperseg, overlap,
        n_averages, fs, resolution, units, function, numerator_units,
        denominator_units, response_units_original, reference_units_original,
        unit_conversion; coords ``unit`` (the spectra's unit), ``unit_original`` and
        ``unit_factor`` over ``channel``.

    Raises
    ------
    InputError
        Missing reference, impossible FRF type for the reference, band above Nyquist,
        record shorter than a segment, NaN/inf samples, unknown window or estimator.
    """
    _rec.check_recording(rec)
    if method not in (None, "welch", "sine-dwell"):
        raise InputError(f"unknown FRF method {method!r}; expected welch or sine-dwell")
    if method == "welch" and dwells is not None:
        raise InputError("a dwell schedule (--dwells) applies to the sine-dwell method, not to welch")
    if method == "sine-dwell" or (method is None and (dwells is not None or _dwell.has_schedule(rec))):
        return _dwell.estimate_dwell_frf(rec, reference, dwells=dwells, settle_fraction=settle_fraction,
                                         settle_cycles=settle_cycles, band=band,
                                         frf_type=frf_type)
    estimator = _check_estimator(estimator)
    fs = float(rec.attrs["fs"])
    names = [str(c) for c in rec["channel"].values]
    refs = _rec.select_reference(rec, reference)
    ref_idx = np.array([names.index(r) for r in refs], dtype=np.int64)
    resp_idx = np.array([i for i, c in enumerate(names) if c not in refs], dtype=np.int64)
    if estimator == "H2" and len(refs) > 1:
        raise InputError("H2 needs exactly one reference; use H1 or Hv with several references")
    units = frftype.plan(rec, refs, [names[i] for i in resp_idx], frf_type)
    n_samples = rec.sizes["time"]
    nperseg, step, n_seg = spectra.segment_layout(n_samples, fs, resolution, overlap)
    n_line = nperseg // 2 + 1  # spectra and FRF (x3 for the temporaries), segment buffers (x4)
    check_memory(16.0 * n_line * len(names) * (len(refs) + 1) ** 2 * 3 * (n_seg if keep_segments else 1)
                 + 32.0 * nperseg * len(names),
                 f"FRF of {len(names)} channels at {fs / nperseg:.3g} Hz resolution ({n_line} lines)")
    win = spectra.get_window(window, nperseg)
    window = window.lower() if isinstance(window, str) else "custom"
    spectra.check_overlap(win, step, window, overlap)
    lines, freqs = _lines(nperseg, fs, band)
    scale = units["scale"]
    accel = rec["accel"]

    def read(start, stop):
        return accel.isel(time=slice(start, stop)).values

    density = _density(freqs, nperseg, fs, win)
    cross, auto = spectra.welch_sums(read, scale, win, step, n_seg, lines, names, ref_idx,
                                     per_segment=keep_segments, block_segments=block_segments,
                                     threads=threads)
    if keep_segments:
        seg_cross = (cross * density).transpose(0, 3, 1, 2)  # (segment, frequency, channel, reference)
        seg_auto = (auto * density).transpose(0, 2, 1)
        cross, auto = cross.sum(axis=0), auto.sum(axis=0)
    cross_da = xr.DataArray((cross * (density / n_seg)).transpose(2, 0, 1),
                            dims=("frequency", "channel", "reference"))
    psd_da = xr.DataArray((auto * (density / n_seg)).T, dims=("frequency", "channel"),
                          attrs={"units": "(unit)^2/Hz, unit in coord unit"})
    response_names = [names[i] for i in resp_idx]
    coords = {"channel": ("channel", np.asarray(names, dtype=object)), **frftype.unit_coords(units)}
    spectra_ds = xr.Dataset({"cross": cross_da, "psd": psd_da}, attrs=units["attrs"]).assign_coords(
        frequency=("frequency", freqs, {"units": "Hz"}),
        response=("response", np.asarray(response_names, dtype=object)),
        reference=("reference", np.asarray(refs, dtype=object)), **coords)
    frf, coh = frf_from_spectra(spectra_ds, estimator)
    data_vars = {"cross": cross_da, "psd": psd_da}
    if keep_segments:
        data_vars["segment_cross"] = (("segment", "frequency", "channel", "reference"), seg_cross)
        data_vars["segment_auto"] = (("segment", "frequency", "channel"), seg_auto)
    return _contract.make_frf(
        frf.values, freqs, response_names, refs, function=units["attrs"]["function"],
        units=units["attrs"]["units"], estimator=estimator, coherence=coh.values, fs=fs, window=window,
        nperseg=nperseg, noverlap=nperseg - step, overlap=(nperseg - step) / nperseg, n_averages=n_seg,
        resolution=fs / nperseg, excitation=str(rec.attrs.get("excitation", "")),
        response_coords=_response_coords(rec, resp_idx), reference_coords=_reference_coords(rec, ref_idx),
        coords=coords, data_vars=data_vars, attrs={**_unit_attrs(units), "detrend": "constant"},
        source="FRF estimate")


def _unit_attrs(units):
    """The unit attrs of a :func:`hcdamp.ema.frftype.plan` besides ``function`` and ``units``."""
    return {k: v for k, v in units["attrs"].items() if k not in ("function", "units")}


def _response_coords(rec, idx):
    """Coords x, y, direction, node of the response channels at positions `idx` of `rec`."""
    return {k: (rec[k].values[idx], dict(rec[k].attrs)) for k in ("x", "y", "direction", "node") if k in rec.coords}


def _reference_coords(rec, idx):
    """Coords reference_direction, reference_node of the reference channels at positions `idx`."""
    return {f"reference_{k}": rec[k].values[idx] for k in ("direction", "node") if k in rec.coords}


def _check_estimator(estimator):
    for e in ESTIMATORS:
        if str(estimator).lower() == e.lower():
            return e
    raise InputError(f"unknown estimator {estimator!r}; expected one of {', '.join(ESTIMATORS)}")


def frf_from_spectra(ds, estimator="H1", cross=None, psd=None):
    """FRF and coherence from averaged spectra.

    Parameters
    ----------
    ds : xarray.Dataset
        An FRF dataset from :func:`estimate_frf` (for its coords and channel lists).
    estimator : {"H1", "H2", "Hv"}
    cross, psd : DataArray, optional
        Averaged spectra to use instead of ``ds.cross`` and ``ds.psd`` (same dims),
        e.g. a bootstrap average.

    Returns
    -------
    frf : DataArray (frequency, response, reference), complex128
    coherence : DataArray (frequency, response), float64
        Multiple coherence of each response with all references.

    Warns
    -----
    RuntimeWarning
        If the references' cross-spectral matrix is ill-conditioned (coherent
        references) at some lines: H1/Hv are then meaningless there.
    """
    estimator = _check_estimator(estimator)
    cross = ds["cross"] if cross is None else cross
    psd = ds["psd"] if psd is None else psd
    refs = list(ds["reference"].values)
    resp = list(ds["response"].values)
    # positional indexing: .sel costs milliseconds per call here
    cross = cross.transpose("frequency", "channel", "reference")
    psd = psd.transpose("frequency", "channel")
    s_all = cross.values[:, _positions(cross, refs + resp)]
    s_xx = s_all[:, :len(refs)].transpose(0, 2, 1)  # [f, j, k] = E[conj(x_j) x_k]
    s_xy = s_all[:, len(refs):].transpose(0, 2, 1)  # [f, j, i] = E[conj(x_j) y_i]
    s_yy = psd.values[:, _positions(psd, resp)]  # [f, i]
    n_ref = len(refs)
    if n_ref == 1:
        h1 = s_xy[:, 0, :, None] / s_xx[:, 0, 0, None, None]
    else:
        good = np.linalg.cond(s_xx) < REFERENCE_CONDITION
        if not good.all():
            warnings.warn(f"reference channels are coherent at {np.sum(~good)} of {good.size} lines "
                          f"(condition number > {REFERENCE_CONDITION:g}): H1 is NaN and Hv unreliable there",
                          RuntimeWarning, stacklevel=2)
        h1 = np.full((s_xy.shape[0], s_xy.shape[2], n_ref), np.nan + 0j)
        h1[good] = np.linalg.solve(s_xx[good], s_xy[good]).transpose(0, 2, 1)  # [f, i, j]
    with np.errstate(invalid="ignore", divide="ignore"):
        coherence = np.einsum("fji,fij->fi", np.conj(s_xy), h1).real / s_yy
        if estimator == "H1":
            h = h1
        elif estimator == "H2":
            if n_ref != 1:
                raise InputError("H2 needs exactly one reference; use H1 or Hv with several references")
            h = (s_yy / np.conj(s_xy[:, 0, :]))[:, :, None]
        else:
            h = _hv(s_xx, s_xy, s_yy)
    function = ds.attrs.get("function", "transmissibility")
    if function in frftype.TYPES and function not in ("transmissibility", "accelerance"):
        h = h * frftype.type_factor(ds["frequency"].values, function)[:, None, None]
    dims = ("frequency", "response", "reference")
    frf = xr.DataArray(h, dims=dims, coords=_coords(ds, dims),
                       attrs={"units": ds.attrs.get("units", ""), "estimator": estimator,
                              "long_name": ds.attrs.get("function", "frf")})
    coh = xr.DataArray(coherence, dims=dims[:2], coords=_coords(ds, dims[:2]),
                       attrs={"units": "1", "long_name": "multiple coherence"})
    return frf, coh


def _positions(da, channels):
    """Positions of `channels` along the channel dim of `da`."""
    index = {c: i for i, c in enumerate(da["channel"].values)}
    return [index[c] for c in channels]


def _coords(ds, dims):
    """The coordinates of `ds` that live on `dims` (as Variables: building DataArrays costs ms)."""
    return {k: ds.variables[k] for k in ds.coords if set(ds.variables[k].dims) <= set(dims)}


def _hv(s_xx, s_xy, s_yy):
    """Total-least-squares FRF per response: smallest eigenvector of the [x; y] spectral matrix."""
    n_f, n_ref, n_resp = s_xy.shape
    g = np.empty((n_f, n_resp, n_ref + 1, n_ref + 1), dtype=np.complex128)
    g[:, :, :n_ref, :n_ref] = s_xx[:, None]
    g[:, :, :n_ref, n_ref] = s_xy.transpose(0, 2, 1)
    g[:, :, n_ref, :n_ref] = np.conj(s_xy.transpose(0, 2, 1))
    g[:, :, n_ref, n_ref] = s_yy
    # scale each matrix to unit trace so the eigen-solver sees well-balanced entries
    trace = np.einsum("fiaa->fi", g).real
    g /= np.where(trace > 0, trace, 1.0)[:, :, None, None]
    _, vec = np.linalg.eigh(g)
    v = vec[..., 0]  # eigenvector of the smallest eigenvalue, shape (f, i, n_ref + 1)
    return -v[..., :n_ref] / v[..., n_ref:]


def frf_from_segments(ds, weights=None, estimator=None):
    """FRF and coherence from a weighted average of kept segment spectra (bootstrap).

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`estimate_frf` with ``keep_segments=True``.
    weights : array_like, shape (segment,), optional
        Non-negative weights, e.g. multinomial counts of a bootstrap resample.  Note
        that overlapping segments are correlated (2/3 overlap: neighbours share 2/3
        of their samples): resample blocks of ⌈1/(1−overlap)⌉ consecutive segments
        for honest intervals.
    estimator : str, optional
        Default: the dataset's estimator.

    Returns
    -------
    frf, coherence : DataArray
        As :func:`frf_from_spectra`.
    """
    if "segment_cross" not in ds:
        raise InputError("the FRF was estimated without keep_segments=True: no segment spectra to resample")
    n_seg = ds.sizes["segment"]
    w = np.ones(n_seg) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != (n_seg,) or np.any(w < 0) or w.sum() <= 0:
        raise InputError(f"weights must be {n_seg} non-negative numbers with a positive sum")
    w = xr.DataArray(w / w.sum(), dims="segment")
    cross = (ds["segment_cross"] * w).sum("segment")
    psd = (ds["segment_auto"] * w).sum("segment")
    return frf_from_spectra(ds, estimator or ds.attrs["estimator"], cross=cross, psd=psd)
