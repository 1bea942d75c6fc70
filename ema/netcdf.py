"""Recordings and FRFs as NetCDF4/HDF5 files (h5netcdf), read lazily.

:func:`open_recording` opens the file without reading the samples: ``accel`` is
read block by block when the FRF estimator streams it, so a recording larger than
memory can be processed.  :func:`write_recording` stores ``accel`` in chunks of
(all channels × :data:`TIME_CHUNK` samples) so that those block reads are cheap.
"""

import numpy as np
import xarray as xr

from hcdamp.data.atomic import write_netcdf
from hcdamp.data.datasets.frf import check_frf, upgrade_frf
from hcdamp.data.datasets.recording import check_recording
from hcdamp.data.errors import InputError

#: Samples per chunk along time in written recordings.
TIME_CHUNK = 65536


def _open(path):
    try:
        return xr.open_dataset(path, engine="h5netcdf", cache=False)
    except FileNotFoundError:
        raise
    except Exception as exc:  # h5py/h5netcdf raise OSError, ValueError, KeyError on corrupt files
        raise InputError(f"{path}: not a readable NetCDF4/HDF5 file ({type(exc).__name__}: {exc})") from None


def open_recording(path):
    """Open a recording file lazily (samples are read on access).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.nc`` / ``.h5`` file in the recording schema.

    Returns
    -------
    xarray.Dataset
        Lazily indexed; ``rec.accel.isel(time=slice(a, b)).values`` reads only that block.

    Raises
    ------
    InputError
        Unreadable file or not the recording schema (metadata checked; samples are
        checked for NaN/inf as they are read by the FRF estimator).
    """
    ds = _open(path)
    try:
        check_recording(ds, source=str(path))
    except InputError:
        ds.close()
        raise
    return ds


def write_recording(rec, path):
    """Write a recording to NetCDF4/HDF5, chunked along time, atomically."""
    check_recording(rec)
    out = rec.copy()
    n_ch, n_t = rec["accel"].shape
    out["accel"].encoding = {"chunksizes": (n_ch, min(n_t, TIME_CHUNK)), "dtype": np.float32}
    write_netcdf(out, path)


def write_frf(ds, path):
    """Write an FRF dataset (complex128 ``frf``) to NetCDF4/HDF5, atomically."""
    check_frf(ds)
    write_netcdf(ds, path)


def read_frf(path):
    """Read an FRF dataset written by :func:`write_frf` (loaded into memory).

    Raises
    ------
    InputError
        Unreadable file or not the FRF schema (:func:`hcdamp.data.datasets.frf.check_frf`;
        files of older hcdamp versions are first completed by
        :func:`hcdamp.data.datasets.frf.upgrade_frf`).
    """
    ds = _open(path)
    with ds:
        ds = upgrade_frf(ds)
        check_frf(ds, source=str(path))
        return ds.load()
