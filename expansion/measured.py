"""Measured modes as expansion input: checked, aligned to the sensor map, made real.

Expansion is a real (undamped) model operation, so complex measured shapes are first
rotated to their best real representation: each shape is multiplied by e^{-i theta},
theta = arg(sum phi_k^2) / 2, which maximises |Re phi|^2, and the real part is kept.
The mode phase collinearity (MPC, 1 = perfectly real mode) says what was lost.
"""

import numpy as np
import xarray as xr

from hcdamp.data.errors import InputError


def real_shapes(shape):
    """Best real representation of complex shapes, and their MPC.

    Parameters
    ----------
    shape : array_like
        (n_modes, n_sensors), real or complex.

    Returns
    -------
    real : numpy.ndarray
        (n_modes, n_sensors) real shapes.
    mpc : numpy.ndarray
        (n_modes,) mode phase collinearity in [0, 1].
    """
    z = np.atleast_2d(np.asarray(shape, dtype=complex))
    s2 = np.sum(z**2, axis=1)
    rotated = z * np.exp(-0.5j * np.angle(s2))[:, None]
    re, im = rotated.real, rotated.imag
    sxx, syy, sxy = (re**2).sum(1), (im**2).sum(1), (re * im).sum(1)
    # MPC from the eigenvalues of the 2x2 covariance of (Re, Im)
    disc = np.sqrt((sxx - syy) ** 2 + 4 * sxy**2)
    l1, l2 = (sxx + syy + disc) / 2, (sxx + syy - disc) / 2
    mpc = np.where(l1 + l2 > 0, ((l1 - l2) / np.maximum(l1 + l2, 1e-300)) ** 2, 1.0)
    return re, mpc


def align_measured(modes, channels):
    """Check a modes Dataset and return its frequencies and real shapes in sensor-map order.

    Parameters
    ----------
    modes : xarray.Dataset
        ``frequency(mode)`` Hz and ``shape(mode, channel)`` (or ``shape(mode, dof)`` with a
        ``channel`` coord on ``dof``), real or complex.
    channels : list of str
        Sensor names of the :class:`~hcdamp.expansion.sensors.SensorMap`.

    Returns
    -------
    frequency : numpy.ndarray
        (n_modes,) Hz.
    phi_m : numpy.ndarray
        (n_modes, n_channels_used) real shapes.
    rows : numpy.ndarray
        Rows of the sensor map the shape columns belong to.
    mpc : numpy.ndarray
        (n_modes,) mode phase collinearity of the input.
    """
    if "frequency" not in modes or "shape" not in modes:
        raise InputError("modes need variables frequency(mode) and shape(mode, channel)")
    shape = modes["shape"]
    other = [d for d in shape.dims if d != "mode"]
    if shape.ndim != 2 or "mode" not in shape.dims:
        raise InputError(f"shape must have dims (mode, channel), got {shape.dims}")
    names = [str(c) for c in (shape[other[0]].values if "channel" not in shape.coords else shape["channel"].values)]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"the modes name sensors more than once: {', '.join(dup)}")
    unknown = [n for n in names if n not in channels]
    if unknown:
        raise InputError(f"the modes name sensors that are not in the sensor table: {', '.join(unknown)}")
    f = np.atleast_1d(np.asarray(modes["frequency"].values, dtype=float))
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InputError(f"measured frequencies must be finite and > 0 Hz, got {f.tolist()}")
    values = np.asarray(shape.transpose("mode", other[0]).values)
    if not np.all(np.isfinite(values)):
        raise InputError("measured shapes have non-finite entries")
    if np.any(np.linalg.norm(values, axis=1) == 0):
        raise InputError("a measured shape is all zeros")
    phi_m, mpc = real_shapes(values)
    return f, phi_m, np.array([channels.index(n) for n in names]), mpc


def measured_modes(frequency_hz, shape, channels):
    """Build a measured-modes Dataset (frequency(mode), shape(mode, channel))."""
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    return xr.Dataset(
        {"frequency": ("mode", f, {"units": "Hz"}), "shape": (("mode", "channel"), np.atleast_2d(shape))},
        coords={"mode": np.arange(1, f.size + 1), "channel": list(channels)},
    )
