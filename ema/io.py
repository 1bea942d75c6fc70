"""Read a recording from any supported file, chosen by extension."""

from pathlib import Path

from hcdamp.data.errors import InputError, about
from hcdamp.ema import csvio, netcdf, uff

_READERS = {
    ".uff": uff.read_recording_uff,
    ".unv": uff.read_recording_uff,
    ".nc": netcdf.open_recording,
    ".nc4": netcdf.open_recording,
    ".h5": netcdf.open_recording,
    ".hdf5": netcdf.open_recording,
    ".csv": csvio.read_recording_csv,
}


def read_recording(path):
    """Read a recording: ``.uff``/``.unv`` (58/58b), ``.nc``/``.h5`` (lazy), ``.csv``.

    Raises
    ------
    FileNotFoundError
        Missing file.
    InputError
        Unknown extension or bad content (see the format readers).
    """
    path = Path(path)
    reader = _READERS.get(path.suffix.lower())
    if reader is None:
        raise InputError(f"{path}: unknown recording format {path.suffix!r}; expected one of {', '.join(_READERS)}")
    if not path.is_file():
        raise FileNotFoundError(2, "No such file", str(path))
    with about(path):  # unit and content errors name the file
        return reader(path)
