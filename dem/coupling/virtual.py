"""The virtual recording of a simulated shaker test, in the recording schema of docs/formats.md.

``dem`` must not import ``ema``; this module writes the same schema ``ema.recording``
reads: ``accel(channel, time)`` float32 in g, per-channel coords ``x``, ``y`` (m),
``direction``, ``unit``, ``is_reference``, ``node`` (-1), ``sensitivity`` (NaN), attrs
``schema="recording"``, ``schema_version=1``, ``fs``, ``excitation``,
``start_timestamp``, and for a stepped sine the dwell schedule (``dwell_frequencies_hz``,
``dwell_starts_s``, ``dwell_durations_s``) that the sine-dwell FRF estimator reads.  The base
channel (the shaker table, the reference) is last.
"""

import numpy as np
import xarray as xr

from hcdamp.dem.coupling.excitation import dwell_schedule
from hcdamp.data.constants import G

SCHEMA_VERSION = 1


def virtual_recording(accel_sensors, accel_base, sensors, fs, excitation, attrs=None):
    """Build a recording Dataset from simulated absolute accelerations.

    Parameters
    ----------
    accel_sensors : numpy.ndarray
        ``(n_sensors, n_time)`` absolute acceleration at the sensors, m/s^2.
    accel_base : numpy.ndarray
        ``(n_time,)`` base acceleration, m/s^2.
    sensors : xarray.Dataset
        Over ``channel`` with coords ``x``, ``y`` (m) and ``direction``.
    fs : float
        Sampling rate, Hz.
    excitation : dem.coupling.scene.Excitation or str
        The excitation (described in the ``excitation`` attr; a stepped sine adds its dwell
        schedule, times from the first sample), or just its description.
    attrs : dict, optional
        Extra attributes (simulation settings: fidelity, cells per representative, ...).

    Returns
    -------
    xarray.Dataset
        Recording schema, unit "g".
    """
    accel = np.vstack([np.asarray(accel_sensors), np.asarray(accel_base)[None, :]]) / G
    names = [str(c) for c in sensors.channel.values] + ["base"]
    n = len(names)
    coords = {
        "channel": ("channel", np.asarray(names, dtype=object)),
        "time": ("time", np.arange(accel.shape[1]) / fs, {"units": "s"}),
        "x": ("channel", np.append(sensors.x.values, np.nan), {"units": "m"}),
        "y": ("channel", np.append(sensors.y.values, np.nan), {"units": "m"}),
        "direction": ("channel", np.asarray([str(d) for d in sensors.direction.values] + ["+Z"], dtype=object)),
        "unit": ("channel", np.asarray(["g"] * n, dtype=object)),
        "is_reference": ("channel", np.arange(n) == n - 1),
        "node": ("channel", np.full(n, -1, dtype=np.int64)),
        "sensitivity": ("channel", np.full(n, np.nan), {"units": "mV/unit"}),
    }
    described = excitation.describe() if hasattr(excitation, "describe") else str(excitation)
    base_attrs = {
        "schema": "recording",
        "schema_version": SCHEMA_VERSION,
        "fs": float(fs),
        "excitation": described,
        "start_timestamp": "",
        "source": "hcdamp simulate (virtual shaker test)",
    }
    if hasattr(excitation, "kind"):
        base_attrs.update(dwell_schedule(excitation))
    base_attrs.update(attrs or {})
    da = xr.DataArray(accel.astype(np.float32), dims=("channel", "time"),
                      attrs={"long_name": "absolute acceleration", "units": "see coord unit"})
    return xr.Dataset({"accel": da}, coords=coords, attrs=base_attrs)
