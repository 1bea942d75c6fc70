"""Atomic file output: write to a temporary file beside the target, then rename.

A reader never sees a half-written file, and a failed or interrupted writer leaves
nothing behind.  An error of the writer names the destination, never the temporary
file (the user never asked for that name).
"""

import contextlib
import os
import tempfile
import warnings
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path, suffix=None):
    """Yield a temporary path in the target's folder; rename it onto `path` on success.

    Parameters
    ----------
    path : str or os.PathLike
        Final destination.  Its parent folder is created if missing.
    suffix : str, optional
        Suffix of the temporary file (defaults to the target's, so libraries that
        choose a format by extension still do).

    Yields
    ------
    pathlib.Path
        Where the caller writes.  Removed if the body raises.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=path.suffix if suffix is None else suffix, dir=path.parent
    )
    os.close(fd)
    tmp = Path(tmp)
    try:
        try:
            yield tmp
            # mkstemp creates the file private (0600); give it the mode an ordinary open() would.
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, path)
        except OSError as exc:
            raise _named(exc, tmp, path) from None
    finally:
        if tmp.exists():
            tmp.unlink()


def _named(exc, tmp, path):
    """`exc` (an OSError about the temporary file `tmp`) about `path` instead."""
    def user(text):
        return str(text).replace(str(tmp), str(path)).replace(tmp.name, path.name)

    if exc.errno is not None and exc.strerror is not None:
        return type(exc)(exc.errno, user(exc.strerror), str(path))
    text = user(exc.args[0] if exc.args else exc)
    try:
        return type(exc)(text)
    except TypeError:  # a subclass with another constructor
        return OSError(text)


def write_netcdf(dataset, path):
    """Write an xarray Dataset to NetCDF4/HDF5 (h5netcdf, complex allowed), atomically.

    Parameters
    ----------
    dataset : xarray.Dataset
        What to write; complex variables are stored as HDF5 compound types.
    path : str or os.PathLike
        Destination (``.nc`` or ``.h5``).
    """
    with atomic_path(path) as tmp, warnings.catch_warnings():
        # Complex variables are an HDF5 compound type outside strict NetCDF-4; h5netcdf says so
        # on every write.  The files stay readable by h5netcdf, h5py and xarray.
        warnings.filterwarnings("ignore", message=".*invalid netcdf features", category=UserWarning)
        dataset.to_netcdf(tmp, engine="h5netcdf", invalid_netcdf=True)
