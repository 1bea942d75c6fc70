"""SDyPy SEP005 adapters: a recording as a list of channel dicts, and back.

SEP005 (``sdypy_sep005``) describes one channel per dict with the compulsory keys
``data``, ``name``, ``unit_str`` and ``fs`` (or ``time``), and optional
``quantity`` ("a" for acceleration), ``start_timestamp``, ``group``; extra keys are
allowed.  We add ``x``, ``y`` (m), ``direction``, ``node``, ``is_reference`` and
``sensitivity`` as extra keys, and on every channel the recording's ``excitation`` and its
sine-dwell schedule (``dwell_frequencies_hz``, ``dwell_starts_s``, ``dwell_durations_s`` as
lists), so a round trip keeps the recording's metadata.
"""

import numpy as np
from sdypy_sep005.sep005 import assert_sep005

from hcdamp.data.errors import InputError
from hcdamp.ema import recording as _rec

_EXTRA = ("x", "y", "direction", "node", "is_reference", "sensitivity")


def to_sep005(rec):
    """Return the recording as SEP005 channel dicts (validated with ``sdypy_sep005``).

    Parameters
    ----------
    rec : xarray.Dataset
        A recording.

    Returns
    -------
    list of dict
        One dict per channel; ``data`` is a float64 array in the channel's unit.
    """
    _rec.check_recording(rec)
    out = []
    stamp = rec.attrs.get("start_timestamp") or None
    for i, name in enumerate(rec["channel"].values):
        ch = {
            "name": str(name),
            "data": rec["accel"].isel(channel=i).values.astype(np.float64),
            "unit_str": str(rec["unit"].values[i]),
            "fs": float(rec.attrs["fs"]),
            "quantity": "a",
            "group": "reference" if bool(rec["is_reference"].values[i]) else "response",
        }
        if stamp:
            ch["start_timestamp"] = stamp
        ch["excitation"] = str(rec.attrs.get("excitation", ""))
        for key in _rec.DWELL_ATTRS:
            if key in rec.attrs:
                ch[key] = [float(v) for v in np.atleast_1d(rec.attrs[key])]
        for key in _EXTRA:
            if key in rec.coords:
                value = rec[key].values[i]
                ch[key] = value.item() if hasattr(value, "item") else value
        out.append(ch)
    assert_sep005(out)
    return out


def from_sep005(channels, excitation=None):
    """Build a recording from SEP005 channel dicts.

    Parameters
    ----------
    channels : list of dict
        SEP005 channels (acceleration, all with the same rate and length).
    excitation : str, optional
        Recording attr ``excitation``; default the channels' ``excitation`` key (as
        :func:`to_sep005` writes it), else "".

    Raises
    ------
    InputError
        Not SEP005-valid, channels with different rates, lengths or start times, NaN
        samples, non-acceleration units.
    """
    try:
        assert_sep005(list(channels))
    except Exception as exc:  # pydantic ValidationError
        raise InputError(f"not valid SEP005 data: {str(exc).splitlines()[0]}") from None
    if not channels:
        raise InputError("no SEP005 channels")
    rates = []
    for ch in channels:
        if ch.get("fs") is not None:
            rates.append(float(ch["fs"]))
        else:
            t = np.asarray(ch["time"], float)
            rates.append(1.0 / np.median(np.diff(t)) if t.size > 1 else np.nan)
    if not np.allclose(rates, rates[0], rtol=1e-9):
        raise InputError(f"SEP005 channels have different sampling rates: {sorted(set(rates))}")
    stamps = {ch.get("start_timestamp") for ch in channels}
    if len(stamps) > 1:
        raise InputError("SEP005 channels start at different timestamps")
    time = channels[0].get("time") if channels[0].get("fs") is None else None
    meta = {key: [ch.get(key) for ch in channels] for key in _EXTRA}
    kwargs = {key: value for key, value in meta.items() if all(v is not None for v in value)}
    if "is_reference" not in kwargs:
        kwargs["is_reference"] = [ch.get("group") == "reference" for ch in channels]
    if excitation is None:
        excitation = str(channels[0].get("excitation", "") or "")
    dwell = {key: channels[0][key] for key in _rec.DWELL_ATTRS if channels[0].get(key) is not None}
    return _rec.make_recording(
        [np.asarray(ch["data"], dtype=float) for ch in channels], [ch["name"] for ch in channels],
        None if time is not None else rates[0], time=time, unit=[ch["unit_str"] for ch in channels],
        excitation=excitation, start_timestamp=stamps.pop() or "", source="SEP005 data",
        attrs={k: np.asarray(v, dtype=float) for k, v in dwell.items()}, **kwargs,
    )
