"""The recording schema: accelerometer time histories as an ``xarray.Dataset``.

A recording holds ``accel(channel, time)`` (float32) with, per channel, the coords
``x``, ``y`` (m, plate frame), ``direction`` ("+Z"), ``unit`` (canonical, :mod:`hcdamp.ema.units`: "g", "m/s2", ... or "N", "lbf" for force channels),
``is_reference`` (bool), ``node`` (int, -1 if unknown) and ``sensitivity``
(mV per unit, NaN if unknown); attrs ``schema="recording"``, ``schema_version``,
``fs`` (Hz), ``excitation`` (text) and ``start_timestamp`` (ISO 8601 or "").

Every reader (UFF, NetCDF, CSV, SEP005) ends in :func:`make_recording`, which is the
one place where user data is validated.
"""

import numpy as np
import xarray as xr

from hcdamp.data.errors import InputError

SCHEMA = "recording"
SCHEMA_VERSION = 1

from hcdamp.ema import units as _units
from hcdamp.ema.units import G  # noqa: F401  (re-exported: the recording's g)

#: Quantities a recording's channels may measure: accelerometers, and force gauges or
#: impedance heads for force-referenced FRFs.
QUANTITIES = ("acceleration", "force")

#: Canonical acceleration unit -> size in m/s².
UNIT_SCALE = {u: s for u, (q, s) in _units.UNITS.items() if q == "acceleration"}

#: Relative tolerance on sample spacing before a time base counts as non-uniform.
TIME_TOLERANCE = 1e-3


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


def unit_factor(from_unit, to_unit):
    """Return the factor that converts values in `from_unit` to `to_unit` (both canonical)."""
    return _units.unit_factor(from_unit, to_unit)


def _per_channel(value, n, default, name, dtype=None):
    """Broadcast an optional per-channel value to a length-`n` array."""
    if value is None:
        value = [default] * n
    elif np.isscalar(value) or isinstance(value, str):
        value = [value] * n
    arr = np.asarray(list(value), dtype=dtype)
    if arr.shape != (n,):
        raise InputError(f"{name} has {arr.size} entries for {n} channels")
    return arr


def _check_time(time, fs, source, rounding=0.0):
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
):
    """Build and validate a recording Dataset.

    Parameters
    ----------
    accel : array_like, shape (channel, time), or sequence of 1-D arrays
        Accelerations in `unit`.  A list of per-channel arrays must have equal lengths.
    channels : sequence of str
        Channel names ("1Z", ..., "base"), unique.
    fs : float, optional
        Sampling rate (Hz).  Required unless `time` is given.
    time : array_like, optional
        Sample times (s); checked for uniform spacing (relative tolerance
        :data:`TIME_TOLERANCE`).  Defaults to ``arange(n) / fs``.
    unit : str or sequence of str
        Per-channel unit, any spelling accepted by :func:`canonical_unit`.
    x, y : float or sequence, optional
        Sensor positions (m, plate frame); NaN if unknown.
    direction : str or sequence of str
        Measurement direction ("+Z").
    is_reference : bool or sequence of bool, optional
        Flags the excitation (reference) channel(s).
    node : int or sequence of int, optional
        Node numbers (UFF); -1 if unknown.
    sensitivity : float or sequence, optional
        Transducer sensitivity (mV per unit), metadata only; NaN if unknown.
    excitation : str
        Description of the excitation ("linear sine sweep 100-1000 Hz, 1 g").
    start_timestamp : str
        ISO 8601 time of the first sample, or "".
    source : str
        File name or origin, used in error messages.
    time_rounding : float or array_like
        Rounding error of the values of `time` (s), one or per sample, from their
        printed precision (CSV: half the last printed digit); widens the spacing
        check by the rounding of each step's two ends.

    Returns
    -------
    xarray.Dataset
        The recording schema (see module docstring).

    Raises
    ------
    InputError
        Mismatched lengths, NaN/inf samples (naming the channels), non-uniform time,
        unknown units, duplicate channel names or a missing sampling rate.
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
    if not np.issubdtype(values.dtype, np.number):
        raise InputError(f"{source}: samples are not numbers")
    n_time = values.shape[1]
    if time is not None:
        if len(time) != n_time:
            raise InputError(f"{source}: time base has {len(time)} samples, channels have {n_time}")
        fs = _check_time(time, fs, source, time_rounding)
    elif fs is None:
        raise InputError(f"{source}: no sampling rate (give fs or a time base)")
    fs = float(fs)
    if not np.isfinite(fs) or fs <= 0:
        raise InputError(f"{source}: sampling rate must be positive, got {fs}")
    if n_time < 2:
        raise InputError(f"{source}: a recording needs at least two samples per channel")
    check_finite(values, channels, source)
    units = [canonical_unit(u, c) for u, c in zip(_per_channel(unit, n, "g", "unit", object), channels)]
    coords = {
        "channel": ("channel", np.asarray(channels, dtype=object)),
        "time": ("time", np.arange(n_time) / fs, {"units": "s"}),
        "x": ("channel", _per_channel(x, n, np.nan, "x", float), {"units": "m"}),
        "y": ("channel", _per_channel(y, n, np.nan, "y", float), {"units": "m"}),
        "direction": ("channel", _per_channel(direction, n, "+Z", "direction", object).astype(str).astype(object)),
        "unit": ("channel", np.asarray(units, dtype=object)),
        "is_reference": ("channel", _per_channel(is_reference, n, False, "is_reference", bool)),
        "node": ("channel", _per_channel(node, n, -1, "node", np.int64)),
        "sensitivity": ("channel", _per_channel(sensitivity, n, np.nan, "sensitivity", float),
                        {"units": "mV/unit"}),
    }
    attrs = {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "fs": fs,
        "excitation": str(excitation),
        "start_timestamp": str(start_timestamp or ""),
    }
    accel_da = xr.DataArray(values.astype(np.float32, copy=False), dims=("channel", "time"),
                            attrs={"long_name": "acceleration", "units": "see coord unit"})
    return xr.Dataset({"accel": accel_da}, coords=coords, attrs=attrs)


def check_recording(ds, source="recording"):
    """Check that a Dataset follows the recording schema (metadata only, no data pass).

    Raises
    ------
    InputError
        If the schema name, the ``accel`` variable, its dims, ``fs`` or a unit is wrong.
    """
    if ds.attrs.get("schema") != SCHEMA:
        raise InputError(f"{source}: not a recording (attribute schema = {ds.attrs.get('schema')!r})")
    if "accel" not in ds or ds["accel"].dims != ("channel", "time"):
        raise InputError(f"{source}: recording needs a variable accel(channel, time)")
    fs = ds.attrs.get("fs")
    if fs is None or not np.isfinite(float(fs)) or float(fs) <= 0:
        raise InputError(f"{source}: recording attribute fs must be a positive sampling rate")
    for c, u in zip(ds["channel"].values, ds["unit"].values):
        canonical_unit(u, c)
    if ds.sizes["time"] < 2:
        raise InputError(f"{source}: a recording needs at least two samples per channel")


def convert_units(rec, unit="m/s2"):
    """Return a copy of `rec` with every channel in one unit.

    Parameters
    ----------
    rec : xarray.Dataset
        A recording.
    unit : str
        Target unit ("g", "m/s2", "mm/s2", ... ; g = 9.80665 m/s²); every channel must
        measure its quantity (InputError otherwise: a force channel cannot become g).
    """
    unit = canonical_unit(unit)
    factors = np.array([unit_factor(canonical_unit(u, c), unit) for c, u in zip(rec["channel"].values, rec["unit"].values)])
    out = rec.copy()
    out["accel"] = (rec["accel"] * xr.DataArray(factors, dims="channel")).astype(np.float32)
    out["accel"].attrs = rec["accel"].attrs
    out = out.assign_coords(unit=("channel", np.asarray([unit] * rec.sizes["channel"], dtype=object)))
    return out


def select_reference(rec, reference=None):
    """Choose the reference (excitation) channel(s) of a recording.

    Parameters
    ----------
    rec : xarray.Dataset
        A recording.
    reference : str, int or sequence of them, optional
        Channel names or node numbers.  When omitted: the channels flagged
        ``is_reference``; else a channel named "base" or starting with "ref"
        (case-insensitive); else InputError.

    Returns
    -------
    list of str
        Reference channel names.

    Raises
    ------
    InputError
        If a requested name/node is not in the recording, or no default applies; the
        message lists the channels.
    """
    names = [str(c) for c in rec["channel"].values]
    listing = ", ".join(names)
    if reference is None:
        flagged = [c for c, f in zip(names, rec["is_reference"].values) if f]
        if flagged:
            return flagged
        named = [c for c in names if c.lower() == "base" or c.lower().startswith("ref")]
        if len(named) == 1:
            return named
        forces = [c for c, u in zip(names, rec["unit"].values)
                  if _units.quantity(canonical_unit(u, c)) == "force"]
        if not named and len(forces) == 1:
            return forces  # an impact hammer or force gauge among accelerometers
        if named:
            raise InputError(
                f"several channels could be the reference ({', '.join(named)}); pick one with "
                f"--reference NAME (channels: {listing})"
            )
        raise InputError(
            f"no reference channel: none is flagged is_reference or named 'base'/'ref*'; "
            f"pick one with --reference NAME (channels: {listing})"
        )
    wanted = [reference] if np.isscalar(reference) or isinstance(reference, str) else list(reference)
    nodes = [int(v) for v in rec["node"].values] if "node" in rec.coords else [-1] * len(names)
    picked = []
    for w in wanted:
        w = str(w).strip()
        if w in names:
            picked.append(w)
            continue
        matches = [c for c, nd in zip(names, nodes) if w.lstrip("+-").isdigit() and nd == int(w) and nd >= 0]
        if len(matches) != 1:
            why = "matches several channels" if matches else "is not a channel name or node"
            raise InputError(f"reference {w!r} {why} (channels: {listing})")
        picked.append(matches[0])
    if len(set(picked)) != len(picked):
        raise InputError(f"reference channels repeat: {', '.join(picked)}")
    if len(picked) == len(names):
        raise InputError("every channel is a reference: no response channel left")
    return picked

