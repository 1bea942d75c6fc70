"""The FRF contract: frequency response functions as an ``xarray.Dataset``.

One module owns the FRF dataset of every producer — Welch and sine-dwell estimates from a
recording, FRFs read from UFF 58 or NetCDF, and simulated FRFs (analytic, L0 model, L1
harmonic balance): its schema version, its constructor (:func:`make_frf`) and its
validator (:func:`check_frf`).

Schema (version 1)
------------------
Data variables

``frf(frequency, response, reference)``
    Complex (complex128 as built), in attr ``units``.  NaN marks a line where the FRF
    could not be estimated (coherent references, a dwell whose reference is not a sine,
    a receptance at 0 Hz), never a silent number.
``coherence(frequency, response)`` or ``coherence(frequency, response, reference)``, optional
    Real, 1 (multiple coherence of a Welch estimate; first-harmonic share of a dwell; 1 for
    an exact FRF).
any other variable
    A producer's extras (``cross``, ``psd``, ``segment_cross``, ``phasor``, ``cell_accel``...),
    documented by the producer.

Coordinates

``frequency`` (frequency)
    Lines, Hz (attr ``units = "Hz"``): finite, non-negative, strictly increasing (evenly
    spaced for Welch, the dwell frequencies for a sine dwell).
``response`` (response), ``reference`` (reference)
    Unique, non-empty channel names.
optional over ``response``: ``x``, ``y`` (m), ``direction`` (text), ``node`` (int);
over ``reference``: ``reference_direction``, ``reference_node``; over ``channel`` (the
spectra's channels): ``unit``, ``unit_original``, ``unit_factor``.

Attributes (required)

``schema = "frf"``, ``schema_version`` (int)
``function``
    One of :data:`FUNCTIONS`: "transmissibility" (g/g), "accelerance" ((m/s2)/N),
    "mobility" ((m/s)/N), "receptance" (m/N), or "frf" (force-referenced FRF of a kind the
    source file does not say).
``units``
    Units of ``frf``, text ("g/g", "(m/s2)/N", ...); "" = the source file does not say.
``estimator``
    "H1", "H2", "Hv" (Welch averaging, :data:`WELCH`), "sine-dwell" (first harmonic per
    dwell), or an estimator of no sampled signal — :data:`EXACT`: "exact" (analytic),
    "model" (L0 lumped model), "harmonic-balance" (L1) — or "unknown" (a file that does
    not say).
``n_averages`` (int)
    Averages (segments; whole cycles fitted in the shortest dwell for a sine dwell); 0 =
    not applicable or unknown.
``overlap`` (float)
    Segment overlap fraction in [0, 1); 0.0 when not applicable or unknown.
``excitation`` (text)
    The recording's excitation, "" = not described.

Attributes (required by the estimator, else absent = unknown or not applicable)

``fs`` (float, Hz, positive)
    Sampling rate of the recording.  Required for :data:`WELCH` and "sine-dwell"; an FRF
    of no sampled signal (:data:`EXACT`) has no ``fs`` attr — never NaN.
``window`` (text)
    Window name ("hann", ..., "custom"); "none" = no window: an exact FRF
    (:data:`EXACT`) or a sine dwell (no smoothing of the peaks); absent = the source does
    not say (a UFF file of another writer).  Required for :data:`WELCH` (not "none").
``nperseg`` (int)
    Segment length, samples.  Required (> 0) for :data:`WELCH`, with ``n_averages`` > 0.

Attributes (optional)

``resolution`` (float, Hz: the line spacing of evenly spaced lines), ``noverlap`` (int,
samples), ``numerator_units``, ``denominator_units``, ``response_units_original``,
``reference_units_original``, ``unit_conversion`` (text, :mod:`hcdamp.ema.frftype`),
``detrend``, and a producer's extras (``fidelity``, ``source``, ``source_format``, ...).

Version 0 (files without ``schema_version``) has the same layout, with only ``frf`` and
the schema name always present: the other attrs are checked only where present.
Files that older hcdamp versions wrote as version 1 without some attrs (simulated FRFs
with ``fs = NaN``, no ``function`` or no ``n_averages``) are read through
:func:`upgrade_frf`, which fills in only what their layout makes unambiguous.
"""

import numpy as np
import xarray as xr

from hcdamp.data.datasets import _checks
from hcdamp.data.errors import InputError

SCHEMA = "frf"
SCHEMA_VERSION = 1

#: FRF kinds (attr ``function``); "frf" = force-referenced, kind not given by the source.
FUNCTIONS = ("transmissibility", "accelerance", "mobility", "receptance", "frf")

#: Welch-averaged estimators (need fs, nperseg, n_averages, a window).
WELCH = ("H1", "H2", "Hv")

#: Estimators of no sampled signal: no ``fs``, window "none", nperseg and n_averages 0.
EXACT = ("exact", "model", "harmonic-balance")

#: Estimators from sampled signals (need ``fs``).
SAMPLED = WELCH + ("sine-dwell",)

#: Attrs :func:`make_frf` sets itself (not accepted in its `attrs`).
RESERVED_ATTRS = ("schema", "schema_version", "function", "units", "estimator", "window", "nperseg",
                  "noverlap", "overlap", "n_averages", "fs", "resolution", "excitation")

#: Relative spread of line spacings under which lines count as evenly spaced.
EVEN_TOLERANCE = 1e-6


def _resolution(frequency):
    """Line spacing (Hz) of evenly spaced lines, else None."""
    if frequency.size < 2:
        return None
    d = np.diff(frequency)
    step = float(np.median(d))
    return step if np.max(np.abs(d - step)) <= EVEN_TOLERANCE * max(step, frequency[-1]) else None


def make_frf(frf, frequency, response, reference, *, function, units, estimator, coherence=None,
             fs=None, window=None, nperseg=None, noverlap=None, overlap=0.0, n_averages=0, resolution=None,
             excitation="", response_coords=None, reference_coords=None, coords=None, data_vars=None,
             attrs=None, source="frf"):
    """Build and validate an FRF Dataset (schema in the module docstring).

    Parameters
    ----------
    frf : array_like, shape (frequency, response, reference), complex
        The FRFs in `units`; a (frequency, response) array is one reference.
    frequency : array_like, shape (frequency,)
        Lines, Hz, strictly increasing.
    response, reference : sequence of str
        Channel names.
    function : str
        One of :data:`FUNCTIONS`.
    units : str
        Units of `frf` ("g/g", "(m/s2)/N", ...).
    estimator : str
        :data:`WELCH`, "sine-dwell", :data:`EXACT` or "unknown".
    coherence : array_like, shape (frequency, response[, reference]), optional
        Real coherence, 1.
    fs : float, optional
        Sampling rate (Hz) of the recording; required for sampled estimators
        (:data:`SAMPLED`); None = no sampled signal (the attr is then absent).
    window : str, optional
        Window name; default "none" for :data:`EXACT` and "sine-dwell", else absent (unknown).
    nperseg : int, optional
        Segment length (samples); None = absent (not applicable or unknown).
    noverlap : int, optional
        Overlapping samples of successive segments; None = not recorded.
    overlap : float
        Overlap fraction in [0, 1).
    n_averages : int
        Averages; 0 = not applicable/unknown.
    resolution : float, optional
        Line spacing (Hz); default: the spacing of evenly spaced lines, absent otherwise
        and for a sine dwell (whose lines are the dwell frequencies).
    excitation : str
        The excitation, "" = not described.
    response_coords, reference_coords : dict, optional
        Coordinates over ``response`` (``x``, ``y`` in m, ``direction``, ``node``) and over
        ``reference`` (``reference_direction``, ``reference_node``): name -> values, or
        name -> (values, attrs).
    coords : dict, optional
        Other coordinates, xarray style (``{"channel": ("channel", names)}``).
    data_vars : dict, optional
        Other variables, xarray style (``{"psd": (("frequency", "channel"), values)}``).
    attrs : dict, optional
        Extra attrs; may not set the :data:`RESERVED_ATTRS`.
    source : str
        Origin, named in error messages.

    Returns
    -------
    xarray.Dataset
        Checked by :func:`check_frf`.

    Raises
    ------
    InputError
        Shapes that disagree with the names and lines, a non-complex `frf`, lines that
        are not finite and increasing, an unknown `function`, a sampled estimator without
        `fs`, or any other defect :func:`check_frf` finds.
    """
    frequency = np.asarray(frequency, dtype=float)
    response = [str(r) for r in response]
    reference = [str(r) for r in reference]
    h = np.asarray(frf)
    if h.ndim == 2:
        h = h[:, :, None]
    if not np.iscomplexobj(h):
        _checks.fail(source, f"frf must be complex, got dtype {h.dtype}")
    shape = (frequency.size, len(response), len(reference))
    if h.shape != shape:
        _checks.fail(source, f"frf has shape {h.shape}, expected (frequency, response, reference) = {shape}")
    data = {"frf": (("frequency", "response", "reference"), h.astype(np.complex128, copy=False),
                    {"units": str(units), "long_name": str(function), "estimator": str(estimator)})}
    if coherence is not None:
        c = np.asarray(coherence)
        dims = ("frequency", "response", "reference")[:c.ndim]
        data["coherence"] = (dims, c, {"units": "1", "long_name": "coherence"})
    data.update(data_vars or {})
    all_coords = {
        "frequency": ("frequency", frequency, {"units": "Hz"}),
        "response": ("response", np.asarray(response, dtype=object)),
        "reference": ("reference", np.asarray(reference, dtype=object)),
    }
    for dim, extra in (("response", response_coords), ("reference", reference_coords)):
        for name, value in (extra or {}).items():
            values, meta = value if isinstance(value, tuple) else (value, {})
            values = np.asarray(values)
            all_coords[name] = (dim, values.astype(object) if values.dtype.kind in "US" else values, meta)
    all_coords.update(coords or {})
    if window is None and estimator in EXACT + ("sine-dwell",):
        window = "none"
    ds_attrs = {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "function": str(function),
        "units": str(units),
        "estimator": str(estimator),
        "overlap": float(overlap),
        "n_averages": int(n_averages),
        "excitation": str(excitation),
    }
    if window is not None:
        ds_attrs["window"] = str(window)
    if nperseg is not None:
        ds_attrs["nperseg"] = int(nperseg)
    if noverlap is not None:
        ds_attrs["noverlap"] = int(noverlap)
    if fs is not None:
        ds_attrs["fs"] = float(fs)
    if resolution is None and estimator != "sine-dwell":  # a dwell's lines are not spaced by its resolution
        resolution = _resolution(frequency)
    resolution = None if resolution is None else float(resolution)
    if resolution is not None:
        ds_attrs["resolution"] = resolution
    ds_attrs.update(_checks.extra_attrs(attrs, RESERVED_ATTRS, source))
    try:
        ds = xr.Dataset(data, coords=all_coords, attrs=ds_attrs)
    except ValueError as exc:  # xarray's own shape checks of the extras
        _checks.fail(source, f"FRF dataset does not fit together ({str(exc).splitlines()[0]})")
    check_frf(ds, source)
    return ds


def check_frf(ds, source="frf"):
    """Check that a Dataset follows the FRF schema (module docstring).

    Reads the coordinates and attrs, and the dtypes of the variables, not the FRF values.

    Parameters
    ----------
    ds : xarray.Dataset
    source : str
        File name or origin, named in the message.

    Returns
    -------
    int
        The schema version (0 for files without ``schema_version``).

    Raises
    ------
    InputError
        One line naming `source` and the first defect found.
    """
    version = _checks.schema(ds, SCHEMA, SCHEMA_VERSION, source, "an FRF dataset")
    dims = ("frequency", "response", "reference")
    if "frf" not in ds or ds["frf"].dims != dims:
        _checks.fail(source, "FRF dataset needs a variable frf(frequency, response, reference)")
    _checks.variable(ds, "frf", dims, source, "complex")
    if "coherence" in ds:
        _checks.variable(ds, "coherence", (dims[:2], dims), source, "float")
    _checks.coord(ds, "frequency", "frequency", source, "float")
    _checks.units_attr(ds, "frequency", "Hz", source, required=False)
    f = ds["frequency"].values
    _checks.increasing(f, "frequency", source)
    if f.size and f[0] < 0:
        _checks.fail(source, f"frequency must be non-negative, got {f[0]:g} Hz")
    _checks.names(ds, "response", source)
    _checks.names(ds, "reference", source)
    for name, kind in (("x", "float"), ("y", "float"), ("direction", "str"), ("node", "int")):
        if _checks.coord(ds, name, "response", source, kind, required=False) and name in ("x", "y"):
            _checks.units_attr(ds, name, "m", source, required=False)
    for name, kind in (("reference_direction", "str"), ("reference_node", "int")):
        _checks.coord(ds, name, "reference", source, kind, required=False)
    a = ds.attrs
    strict = version >= 1
    _checks.attr_str(a, "function", source, required=strict, allowed=FUNCTIONS)
    units = _checks.attr_str(a, "units", source, required=strict)
    if units is not None and ds["frf"].attrs.get("units", units) != units:
        _checks.fail(source, f"frf has units {ds['frf'].attrs['units']!r} but the dataset says {units!r}")
    estimator = _checks.attr_str(a, "estimator", source, required=strict, nonempty=True)
    welch = estimator in WELCH
    window = _checks.attr_str(a, "window", source, required=welch, nonempty=True)
    nperseg = _checks.attr_number(a, "nperseg", source, required=welch, integer=True, minimum=0)
    n_avg = _checks.attr_number(a, "n_averages", source, required=strict, integer=True, minimum=0)
    _checks.attr_number(a, "overlap", source, required=strict, minimum=0.0, below=1.0)
    _checks.attr_number(a, "noverlap", source, required=False, integer=True, minimum=0)
    _checks.attr_str(a, "excitation", source, required=False)
    _checks.attr_number(a, "resolution", source, required=False, minimum=0.0)
    sampled = estimator in SAMPLED
    _checks.attr_number(a, "fs", source, required=sampled, positive=True)
    if welch:
        if not nperseg:
            _checks.fail(source, f"a {estimator} (Welch) FRF needs attribute nperseg > 0")
        if not n_avg:
            _checks.fail(source, f"a {estimator} (Welch) FRF needs attribute n_averages > 0")
        if window == "none":
            _checks.fail(source, f"a {estimator} (Welch) FRF needs its window (attribute window is 'none')")
    return version



def upgrade_frf(ds):
    """Return `ds` with the attrs older hcdamp writers left out or wrote as NaN, where unambiguous.

    Readers call it before :func:`check_frf`; producers build through :func:`make_frf` instead.
    Only these repairs are made (on a shallow copy; `ds` is not changed):

    - ``fs`` NaN of an estimator of no sampled signal (not in :data:`SAMPLED`): removed
      (it meant "not applicable");
    - ``function`` missing with ``units = "g/g"``: "transmissibility" (acceleration over
      acceleration is a transmissibility);
    - ``n_averages`` missing (0) and ``overlap`` missing (0.0), and ``window`` missing
      ("none"), for the estimators of :data:`EXACT` only (no averaging, no window).

    Parameters
    ----------
    ds : xarray.Dataset

    Returns
    -------
    xarray.Dataset
        `ds` itself when nothing is repaired, else a shallow copy with the repaired attrs.
    """
    a = dict(ds.attrs)
    if a.get("schema") != SCHEMA:
        return ds
    estimator = a.get("estimator")
    fs = a.get("fs")
    if estimator not in SAMPLED and isinstance(fs, (float, np.floating)) and np.isnan(fs):
        del a["fs"]
    if "function" not in a and a.get("units") == "g/g":
        a["function"] = "transmissibility"
    if estimator in EXACT:
        a.setdefault("n_averages", 0)
        a.setdefault("overlap", 0.0)
        a.setdefault("window", "none")
    if a == ds.attrs:
        return ds
    out = ds.copy(deep=False)
    out.attrs = a
    return out
