"""The recording contract: accelerometer (and force) time histories as an ``xarray.Dataset``.

One module owns the recording: its schema version, its constructor
(:func:`make_recording`, the one place every reader and simulator builds a recording) and
its validator (:func:`check_recording`, which every reader and consumer calls).

Schema (version 1)
------------------
Data variable

``accel(channel, time)``
    Samples, float32 (any real floating dtype is accepted), in each channel's unit (coord
    ``unit``); attrs ``long_name``, ``units = "see coord unit"``.  Finite (checked by the
    constructor; the validator reads no samples, the FRF estimator checks each block it
    reads).

Coordinates

``channel`` (channel)
    Unique, non-empty names ("1Z", ..., "base").
``time`` (time)
    Sample times, s (attr ``units = "s"``), ``arange(n) / fs``: finite, increasing, its mean
    step ``1 / fs`` within :data:`TIME_TOLERANCE`.  At least two samples.
``unit`` (channel)
    Canonical unit (:mod:`hcdamp.data.units`): an acceleration ("g", "m/s2", "mm/s2",
    "in/s2") or a force ("N", "lbf").
``is_reference`` (channel)
    bool: the excitation (reference) channel(s).
``x``, ``y`` (channel)
    Sensor position in the plate frame, m (attr ``units = "m"``); NaN = unknown.
``direction`` (channel)
    Measurement direction, text ("+Z").
``node`` (channel)
    int64 node number (UFF); -1 = unknown.
``sensitivity`` (channel)
    Transducer sensitivity, mV per unit (attr ``units = "mV/unit"``), metadata only; NaN =
    unknown.

Attributes (required)

``schema = "recording"``, ``schema_version`` (int, :data:`SCHEMA_VERSION`), ``fs`` (float,
Hz, positive), ``excitation`` (text, "" = not described), ``start_timestamp`` (ISO 8601 time
of the first sample, "" = unknown).

Attributes (optional)

The sine-dwell schedule :data:`DWELL_ATTRS` (all three or none: 1-D float arrays of one
length: dwell frequency Hz, start s from the first sample, duration s), and any extra
attrs a producer adds (``source``, ``fidelity``, ...).

Version 0 (files without ``schema_version``) has the same layout; only ``accel``,
``channel``, ``time`` and ``unit`` were always present, so the other per-channel coords
and attrs are checked only where they are present.
"""

import numpy as np
import xarray as xr

from hcdamp.data import units as _units
from hcdamp.data.datasets import _checks
from hcdamp.data.errors import InputError

SCHEMA = "recording"
SCHEMA_VERSION = 1

#: Quantities a recording's channels may measure: accelerometers, and force gauges or
#: impedance heads for force-referenced FRFs.
QUANTITIES = ("acceleration", "force")

#: Relative tolerance on sample spacing before a time base counts as non-uniform.
TIME_TOLERANCE = 1e-3

#: Recording attrs that carry a sine-dwell schedule (frequency Hz, start s, duration s).
DWELL_ATTRS = ("dwell_frequencies_hz", "dwell_starts_s", "dwell_durations_s")

#: Attrs :func:`make_recording` sets itself (not accepted in its `attrs`).
REQUIRED_ATTRS = ("schema", "schema_version", "fs", "excitation", "start_timestamp")

#: Per-channel coordinates and their kinds (version 1: all required).
CHANNEL_COORDS = {"unit": "str", "is_reference": "bool", "x": "float", "y": "float", "direction": "str",
                  "node": "int", "sensitivity": "float"}


def canonical_unit(unit, channel="?"):
    """Return the canonical spelling of a channel's unit ("g", "m/s2", "mm/s2", "N", "lbf", ...).

    Parameters
    ----------
    unit : str
        A unit as written by a data-acquisition system ("g", "G", "m/s^2", "m/s²", ...).
    channel : str
        Channel name, for the error message.

    Raises
    ------
    InputError
        If the unit is not an acceleration or force unit we know.
    """
    return _units.canonical_unit(unit, f"channel {channel!r}", QUANTITIES)


def check_time(time, fs, source, rounding=0.0):
    """Return fs from a time vector, checking it is uniform and increasing.

    Parameters
    ----------
    time : array_like
        Sample times (s).
    fs : float or None
        Sampling rate given besides (Hz), checked against the time base.
    source : str
        For the messages.
    rounding : float or array_like
        Rounding error of the printed time values (s), one or one per sample, e.g.
        0.5e-6 for times printed with 6 decimals: a step may then be off the mean by
        the rounding of its two ends besides the relative :data:`TIME_TOLERANCE`.
        Not credited when the last printed digit exceeds a quarter of the step (the
        column is then too coarse to tell rounding from jitter).

    Notes
    -----
    The step is the mean over the whole record, ``(t[-1] - t[0]) / (n - 1)``, not the
    median step: rounded times make the steps take two values (312 and 313 µs for
    3.2 kHz at 6 decimals) and their median would be off fs by 0.16%.
    """
    time = np.asarray(time, dtype=float)
    if time.ndim != 1 or time.size < 2:
        raise InputError(f"{source}: time base needs at least two samples")
    dt = np.diff(time)
    if not np.all(np.isfinite(time)) or np.any(dt <= 0):
        where = "" if not np.all(np.isfinite(time)) else \
            f" (sample {int(np.argmax(dt <= 0)) + 1} repeats or goes back; printed with too few digits?)"
        raise InputError(f"{source}: time base is not finite and increasing{where}")
    step = (time[-1] - time[0]) / (time.size - 1)
    rounding = np.broadcast_to(np.asarray(rounding, dtype=float), time.shape)
    if 4 * 2 * np.max(rounding) > step:
        rounding = np.zeros(time.shape)  # printed digits too coarse to tell rounding from jitter: not credited
    off = np.abs(dt - step)
    allowed = TIME_TOLERANCE * step + rounding[1:] + rounding[:-1]
    if step <= 0 or np.any(off > allowed):
        i = int(np.argmax(off - allowed))
        raise InputError(
            f"{source}: non-uniform time base (sample {i + 1} at t = {time[i + 1]:.6g} s is "
            f"{off[i] / step:.1%} of a step off the mean step {step:.6g} s)"
        )
    fs_time = 1.0 / step
    slack = TIME_TOLERANCE + (rounding[0] + rounding[-1]) / (step * (time.size - 1))
    if fs is not None and abs(fs_time - fs) > slack * fs:
        raise InputError(f"{source}: time base gives fs = {fs_time:.6g} Hz but fs = {fs:.6g} Hz was given")
    return float(fs if fs is not None else fs_time)


def check_finite(values, channels, source="recording"):
    """Raise InputError naming the channels with NaN or infinite samples.

    Parameters
    ----------
    values : array_like, shape (channel, time)
    channels : sequence of str
    source : str
        What the values came from, for the message.
    """
    bad = ~np.isfinite(values).all(axis=-1)
    if bad.any():
        names = [str(c) for c, b in zip(channels, bad) if b]
        raise InputError(f"{source}: NaN or infinite samples in channel(s) {', '.join(names)}")


def make_recording(
    accel,
    channels,
    fs=None,
    *,
    time=None,
    unit="g",
    x=None,
    y=None,
    direction="+Z",
    is_reference=None,
    node=None,
    sensitivity=None,
    excitation="",
    start_timestamp="",
    source="recording",
    time_rounding=0.0,
    attrs=None,
):
    """Build and validate a recording Dataset (schema in the module docstring).

    Parameters
    ----------
    accel : array_like, shape (channel, time), or sequence of 1-D arrays
        Samples in `unit` (acceleration or force).  A list of per-channel arrays must
        have equal lengths.  Stored as float32.
    channels : sequence of str
        Channel names ("1Z", ..., "base"), unique.
    fs : float, optional
        Sampling rate (Hz).  Required unless `time` is given.
    time : array_like, optional
        Sample times (s); checked for uniform spacing (relative tolerance
        :data:`TIME_TOLERANCE`).  Defaults to ``arange(n) / fs``.
    unit : str or sequence of str
        Per-channel unit, any spelling accepted by :func:`canonical_unit`.  Default "g".
    x, y : float or sequence, optional
        Sensor positions (m, plate frame); default NaN (unknown).
    direction : str or sequence of str
        Measurement direction; default "+Z".
    is_reference : bool or sequence of bool, optional
        Flags the excitation (reference) channel(s); default False.
    node : int or sequence of int, optional
        Node numbers (UFF); default -1 (unknown).
    sensitivity : float or sequence, optional
        Transducer sensitivity (mV per unit), metadata only; default NaN (unknown).
    excitation : str
        Description of the excitation ("linear sine sweep 100-1000 Hz, 1 g"); "" = none.
    start_timestamp : str
        ISO 8601 time of the first sample; "" = unknown.
    source : str
        File name or origin, used in error messages.
    time_rounding : float or array_like
        Rounding error of the values of `time` (s), one or per sample, from their
        printed precision (CSV: half the last printed digit); widens the spacing
        check by the rounding of each step's two ends.
    attrs : dict, optional
        Extra attrs (e.g. the dwell schedule :data:`DWELL_ATTRS`, ``source``,
        ``fidelity``); may not set the :data:`REQUIRED_ATTRS`.

    Returns
    -------
    xarray.Dataset
        The recording schema, checked by :func:`check_recording`.

    Raises
    ------
    InputError
        Mismatched lengths, NaN/inf samples (naming the channels), non-uniform time,
        unknown units, duplicate channel names, a missing sampling rate, a malformed
        dwell schedule in `attrs`.
    """
    channels = [str(c) for c in channels]
    n = len(channels)
    if n == 0:
        raise InputError(f"{source}: no channels")
    if len(set(channels)) != n:
        dup = sorted({c for c in channels if channels.count(c) > 1})
        raise InputError(f"{source}: duplicate channel names {', '.join(dup)}")
    if isinstance(accel, np.ndarray) and accel.ndim == 2:
        values = accel
    else:
        rows = [np.asarray(a) for a in accel]
        lengths = {len(r) for r in rows}
        if len(lengths) > 1:
            detail = ", ".join(f"{c}: {len(r)}" for c, r in zip(channels, rows))
            raise InputError(f"{source}: channels have mismatched lengths ({detail})")
        values = np.stack(rows) if rows else np.empty((0, 0))
    if values.shape[0] != n:
        raise InputError(f"{source}: {values.shape[0]} data rows for {n} channel names")
    if not np.issubdtype(values.dtype, np.number) or np.iscomplexobj(values):
        raise InputError(f"{source}: samples are not real numbers")
    n_time = values.shape[1]
    if time is not None:
        if len(time) != n_time:
            raise InputError(f"{source}: time base has {len(time)} samples, channels have {n_time}")
        fs = check_time(time, fs, source, time_rounding)
    elif fs is None:
        raise InputError(f"{source}: no sampling rate (give fs or a time base)")
    fs = float(fs)
    if not np.isfinite(fs) or fs <= 0:
        raise InputError(f"{source}: sampling rate must be positive, got {fs}")
    if n_time < 2:
        raise InputError(f"{source}: a recording needs at least two samples per channel")
    check_finite(values, channels, source)
    def per(*args):
        return _checks.per_item(*args, items="channels")

    units = [canonical_unit(u, c) for u, c in zip(per(unit, n, "g", "unit", object, source), channels)]
    coords = {
        "channel": ("channel", np.asarray(channels, dtype=object)),
        "time": ("time", np.arange(n_time) / fs, {"units": "s"}),
        "x": ("channel", per(x, n, np.nan, "x", float, source), {"units": "m"}),
        "y": ("channel", per(y, n, np.nan, "y", float, source), {"units": "m"}),
        "direction": ("channel", per(direction, n, "+Z", "direction", object, source).astype(str).astype(object)),
        "unit": ("channel", np.asarray(units, dtype=object)),
        "is_reference": ("channel", per(is_reference, n, False, "is_reference", bool, source)),
        "node": ("channel", per(node, n, -1, "node", np.int64, source)),
        "sensitivity": ("channel", per(sensitivity, n, np.nan, "sensitivity", float, source),
                        {"units": "mV/unit"}),
    }
    ds_attrs = {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "fs": fs,
        "excitation": str(excitation),
        "start_timestamp": str(start_timestamp or ""),
        **_checks.extra_attrs(attrs, REQUIRED_ATTRS, source),
    }
    accel_da = xr.DataArray(values.astype(np.float32, copy=False), dims=("channel", "time"),
                            attrs={"long_name": "acceleration", "units": "see coord unit"})
    ds = xr.Dataset({"accel": accel_da}, coords=coords, attrs=ds_attrs)
    check_recording(ds, source)
    return ds


def check_recording(ds, source="recording"):
    """Check that a Dataset follows the recording schema (metadata only, no pass over the samples).

    Parameters
    ----------
    ds : xarray.Dataset
        In memory or lazily opened.
    source : str
        File name or origin, named in the message.

    Returns
    -------
    int
        The dataset's schema version (0 for files without ``schema_version``).

    Raises
    ------
    InputError
        One line naming `source` and the first defect found: schema name or version, the
        ``accel`` variable (dims, dtype), a coordinate (missing, dims, dtype, duplicate or
        empty channel names, a time base that is not increasing or disagrees with ``fs``),
        a unit that is not an acceleration or force, a required attr (missing, wrong type,
        ``fs`` not positive and finite), an incomplete or malformed dwell schedule.
    """
    version = _checks.schema(ds, SCHEMA, SCHEMA_VERSION, source, "a recording")
    _checks.variable(ds, "accel", ("channel", "time"), source, "float")
    channels = _checks.names(ds, "channel", source)
    _checks.coord(ds, "time", "time", source, "float")
    for name, kind in CHANNEL_COORDS.items():
        _checks.coord(ds, name, "channel", source, kind, required=version >= 1 or name == "unit")
    for c, u in zip(channels, ds["unit"].values):
        try:
            canonical_unit(u, c)
        except InputError as exc:
            _checks.fail(source, str(exc))
    fs = _checks.attr_number(ds.attrs, "fs", source, positive=True)
    for key in ("excitation", "start_timestamp"):
        _checks.attr_str(ds.attrs, key, source, required=version >= 1)
    n = ds.sizes["time"]
    if n < 2:
        _checks.fail(source, "a recording needs at least two samples per channel")
    t = ds["time"].values
    _checks.increasing(t[[0, 1, -1]] if n > 2 else t, "time", source)
    step = (float(t[-1]) - float(t[0])) / (n - 1)
    if abs(step * fs - 1.0) > TIME_TOLERANCE:
        _checks.fail(source, f"time coordinate steps {step:.6g} s but fs = {fs:.6g} Hz")
    for name in ("x", "y"):
        if name in ds.coords:
            _checks.units_attr(ds, name, "m", source, required=version >= 1)
    _check_dwell(ds.attrs, source)
    return version


def _check_dwell(attrs, source):
    """All three dwell attrs or none, 1-D finite numbers of one length."""
    found = [k for k in DWELL_ATTRS if k in attrs]
    if not found:
        return
    if len(found) != len(DWELL_ATTRS):
        _checks.fail(source, f"dwell schedule needs all of {', '.join(DWELL_ATTRS)} (has {', '.join(found)})")
    arrays = []
    for k in DWELL_ATTRS:
        a = np.atleast_1d(np.asarray(attrs[k]))
        if a.ndim != 1 or a.size == 0 or not np.issubdtype(a.dtype, np.number) or not np.all(np.isfinite(a)):
            _checks.fail(source, f"attribute {k} must be a non-empty list of finite numbers")
        arrays.append(a)
    if len({a.size for a in arrays}) != 1:
        _checks.fail(source, f"dwell schedule attrs have different lengths "
                             f"({', '.join(str(a.size) for a in arrays)})")
