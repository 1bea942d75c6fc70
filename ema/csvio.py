"""Recordings as CSV: a time column and one column per channel.

Format::

    # excitation: linear sine sweep 100-1000 Hz
    # start_timestamp: 2024-05-02T10:00:00
    time [s],1Z [g],2Z [g],base [m/s2]
    0.0,0.012,0.010,0.98
    ...

- Lines starting with ``#`` before the header are comments; ``# key: value``
  comments set the recording attrs ``excitation`` and ``start_timestamp``, and the
  sine-dwell schedule ``dwell_frequencies_hz``, ``dwell_starts_s``,
  ``dwell_durations_s`` (space-separated numbers, :mod:`hcdamp.ema.dwell`).
- The first column is the time (s), named ``time`` or ``t`` (optionally ``[s]``).
- Every other header is ``NAME [UNIT]`` with UNIT "g" or "m/s2" (also "m/s^2");
  a header without brackets is in g.  A channel named "base" or "ref*" is the default
  reference (:func:`hcdamp.ema.recording.select_reference`).
- The sampling rate comes from the time column, which must be uniform within the
  precision it is printed with: times written with 6 decimals are rounded to ±0.5 µs,
  so at 3.2 kHz (312.5 µs) the steps read 312 or 313 µs; the spacing check allows
  twice the rounding of the printed values (:func:`time_rounding`).
"""

import io
import re

import numpy as np

from hcdamp.data.atomic import atomic_path
from hcdamp.data.errors import InputError
from hcdamp.ema import dwell as _dwell
from hcdamp.ema import recording as _rec

_NUMBER = re.compile(r"^\s*[+-]?(?:\d*)(?:\.(?P<frac>\d*))?(?:[eE](?P<exp>[+-]?\d+))?\s*$")

_HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*$")


def _split_header(text, source):
    cells = [c.strip() for c in text.strip().split(",")]
    names, units = [], []
    for cell in cells:
        m = _HEADER.match(cell)
        if m is None or not m.group("name"):
            raise InputError(f"{source}: bad column header {cell!r}; expected NAME [UNIT]")
        names.append(m.group("name"))
        units.append(m.group("unit"))
    return names, units


def time_rounding(cells):
    """Rounding error (s) of each time value as printed: half its format's last digit.

    Parameters
    ----------
    cells : sequence of str
        The time column's text ("0.000312", "3.125000e-04", "12").

    Returns
    -------
    ndarray or float
        Per cell, ``0.5 * 10**-D`` for fixed-point cells, D the most decimals of any
        fixed-point cell (0.5e-6 for "%.6f"), and ``0.5 * 10**(e - M)`` for cells with
        an exponent e, M the most mantissa decimals of any such cell ("%.6e");
        0.0 if a cell is not a plain decimal number (then loadtxt decides).

    Notes
    -----
    The most decimals of the column, not each cell's own: formats that drop trailing
    zeros ("%g", Python's repr) print 0.5 as "0.5", which is exact, not rounded to 0.1.
    """
    exps, fracs, has_exp = [], [], []
    for cell in cells:
        m = _NUMBER.match(cell)
        if m is None:
            return 0.0
        exps.append(int(m.group("exp") or 0))
        fracs.append(len(m.group("frac") or ""))
        has_exp.append(m.group("exp") is not None)
    if not exps:
        return 0.0
    exps, fracs, has_exp = np.array(exps), np.array(fracs), np.array(has_exp)
    digits = np.empty(exps.size)
    for mask in (has_exp, ~has_exp):
        if mask.any():
            digits[mask] = exps[mask] - fracs[mask].max()
    return 0.5 * 10.0**digits


def read_recording_csv(path):
    """Read a recording CSV (format in the module docstring).

    Raises
    ------
    InputError
        Missing time column, rows of different lengths, non-numeric cells,
        non-uniform time, NaN samples (naming the channel), unknown units.
    """
    source = str(path)
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    lines = text.splitlines()
    attrs, i = {}, 0
    while i < len(lines) and (lines[i].startswith("#") or not lines[i].strip()):
        key, sep, value = lines[i].lstrip("#").partition(":")
        if sep and key.strip() in ("excitation", "start_timestamp"):
            attrs[key.strip()] = value.strip()
        elif sep and key.strip() in _dwell.ATTRS:
            try:
                attrs[key.strip()] = np.array([float(v) for v in value.split()], dtype=float)
            except ValueError:
                raise InputError(f"{source}: comment {key.strip()} must be space-separated numbers") from None
        i += 1
    if i >= len(lines):
        raise InputError(f"{source}: no header line")
    names, units = _split_header(lines[i], source)
    if names[0].lower() not in ("time", "t") or units[0] not in (None, "s"):
        raise InputError(f"{source}: first column must be the time in s (header 'time [s]'), got {lines[i].split(',')[0]!r}")
    if len(names) < 2:
        raise InputError(f"{source}: no channel columns")
    try:
        table = np.loadtxt(io.StringIO("\n".join(lines[i + 1:])), delimiter=",", ndmin=2, dtype=np.float64)
    except ValueError as exc:
        raise InputError(f"{source}: unreadable data ({str(exc).splitlines()[0]})") from None
    if table.shape[1] != len(names):
        raise InputError(f"{source}: {table.shape[1]} data columns for {len(names)} header names")
    rounding = time_rounding([line.partition(",")[0] for line in lines[i + 1:] if line.strip()])
    if np.size(rounding) not in (1, table.shape[0]):
        rounding = 0.0
    rec = _rec.make_recording(
        table[:, 1:].T, names[1:], time=table[:, 0], time_rounding=rounding, unit=[u or "g" for u in units[1:]],
        excitation=attrs.get("excitation", ""), start_timestamp=attrs.get("start_timestamp", ""), source=source,
    )
    found = [k for k in _dwell.ATTRS if k in attrs]
    if found:
        if len(found) != len(_dwell.ATTRS):
            raise InputError(f"{source}: dwell schedule comments need all of {', '.join(_dwell.ATTRS)}")
        sched = _dwell.schedule(*(attrs[k] for k in _dwell.ATTRS), source=source)
        rec.attrs.update(_dwell.schedule_attrs(sched))
    return rec


def write_recording_csv(rec, path):
    """Write a recording as CSV (format in the module docstring), atomically."""
    _rec.check_recording(rec)
    header = ",".join(["time [s]"] + [f"{c} [{u}]" for c, u in zip(rec["channel"].values, rec["unit"].values)])
    table = np.column_stack([rec["time"].values, rec["accel"].values.T.astype(np.float64)])
    comments = [f"# excitation: {rec.attrs.get('excitation', '')}",
                f"# start_timestamp: {rec.attrs.get('start_timestamp', '')}"]
    if _dwell.has_schedule(rec):
        comments += [f"# {k}: " + " ".join(f"{v:.12g}" for v in np.atleast_1d(rec.attrs[k])) for k in _dwell.ATTRS]
    with atomic_path(path) as tmp:
        np.savetxt(tmp, table, delimiter=",", header="\n".join(comments + [header]), comments="",
                   fmt=["%.12g"] + ["%.9g"] * rec.sizes["channel"])
