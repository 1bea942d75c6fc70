"""Recordings: unit conversion and the choice of reference channels.

The recording schema itself (``accel(channel, time)`` with per-channel coords and attrs
``fs``, ``excitation``, ...), its constructor :func:`make_recording` and its validator
:func:`check_recording` live in the data contract :mod:`hcdamp.data.datasets.recording`;
they are re-exported here for the callers of ``hcdamp.ema.recording``.  Every reader (UFF,
NetCDF, CSV, SEP005) ends in :func:`make_recording`.
"""

import numpy as np
import xarray as xr

from hcdamp.data import units as _units
from hcdamp.data.datasets.recording import (  # noqa: F401  (re-exported: the contract's names)
    QUANTITIES,
    SCHEMA,
    SCHEMA_VERSION,
    TIME_TOLERANCE,
    canonical_unit,
    check_finite,
    check_recording,
    check_time as _check_time,
    make_recording,
)
from hcdamp.data.errors import InputError
from hcdamp.data.units import G  # noqa: F401  (re-exported: the recording's g)

#: Canonical acceleration unit -> size in m/s².
UNIT_SCALE = {u: s for u, (q, s) in _units.UNITS.items() if q == "acceleration"}


def unit_factor(from_unit, to_unit):
    """Return the factor that converts values in `from_unit` to `to_unit` (both canonical)."""
    return _units.unit_factor(from_unit, to_unit)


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

