"""The virtual recording of a simulated shaker test, built by the recording contract
(:func:`hcdamp.data.datasets.recording.make_recording`; docs/formats.md).

``dem`` must not import ``ema``; this module writes the same schema ``ema.recording``
reads: ``accel(channel, time)`` float32 in g, per-channel coords ``x``, ``y`` (m),
``direction``, ``unit``, ``is_reference``, ``node`` (-1), ``sensitivity`` (NaN), attrs
``schema="recording"``, ``schema_version=1``, ``fs``, ``excitation``,
``start_timestamp``, and for a stepped sine the dwell schedule (``dwell_frequencies_hz``,
``dwell_starts_s``, ``dwell_durations_s``) that the sine-dwell FRF estimator reads.  The base
channel (the shaker table, the reference) is last.
"""

import numpy as np

from hcdamp.data.constants import G
from hcdamp.data.datasets.recording import SCHEMA_VERSION, make_recording
from hcdamp.dem.coupling.excitation import dwell_schedule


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
    described = excitation.describe() if hasattr(excitation, "describe") else str(excitation)
    extra = {"source": "hcdamp simulate (virtual shaker test)"}
    if hasattr(excitation, "kind"):
        extra.update(dwell_schedule(excitation))
    extra.update(attrs or {})
    n = sensors.sizes["channel"] + 1
    return make_recording(
        np.vstack([np.asarray(accel_sensors), np.asarray(accel_base)[None, :]]) / G,
        [str(c) for c in sensors.channel.values] + ["base"], fs, unit="g",
        x=np.append(sensors.x.values, np.nan), y=np.append(sensors.y.values, np.nan),
        direction=[str(d) for d in sensors.direction.values] + ["+Z"],
        is_reference=[False] * (n - 1) + [True], excitation=described, attrs=extra, source="virtual recording",
    )
