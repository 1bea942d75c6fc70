"""ema: recordings, FRF estimation and modal identification.

The names below are loaded on first use (PEP 562), so that ``import ema.modal`` does
not pay for the FFT, file-format and CSV stacks behind the recording functions (about
1 s of imports: pyfftw with dask, pyuff, pandas).
"""

import importlib

# --- recordings and FRF estimation: name -> module -------------------------------------------
_HOME = {
    "read_recording_csv": "csvio", "write_recording_csv": "csvio",
    "estimate_dwell_frf": "dwell", "read_schedule_csv": "dwell",
    "check_frf": "frf", "estimate_frf": "frf", "frf_from_segments": "frf", "frf_from_spectra": "frf",
    "read_recording": "io",
    "open_recording": "netcdf", "read_frf": "netcdf", "write_frf": "netcdf", "write_recording": "netcdf",
    "G": "recording", "check_recording": "recording", "convert_units": "recording",
    "make_recording": "recording", "select_reference": "recording",
    "from_sep005": "sep005", "to_sep005": "sep005",
    "get_window": "spectra", "window_corrections": "spectra",
    "read_frf_uff": "uff", "read_recording_uff": "uff", "write_frf_uff": "uff", "write_recording_uff": "uff",
}

__all__ = sorted(_HOME)


def __getattr__(name):
    if name not in _HOME:
        raise AttributeError(f"module 'hcdamp.ema' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_HOME))
