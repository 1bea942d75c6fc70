"""ema: recordings, FRF estimation and modal identification."""

# --- recordings and FRF estimation (ema.recording, ema.io, ema.uff, ema.netcdf, ema.csvio,
# --- ema.sep005, ema.spectra, ema.frf) -----------------------------------------------------------
from ema.csvio import read_recording_csv, write_recording_csv
from ema.frf import check_frf, estimate_frf, frf_from_segments, frf_from_spectra
from ema.io import read_recording
from ema.netcdf import open_recording, read_frf, write_frf, write_recording
from ema.recording import G, check_recording, convert_units, make_recording, select_reference
from ema.sep005 import from_sep005, to_sep005
from ema.spectra import get_window, window_corrections
from ema.uff import read_frf_uff, read_recording_uff, write_frf_uff, write_recording_uff

__all__ = [
    "G", "check_frf", "check_recording", "convert_units", "estimate_frf", "frf_from_segments",
    "frf_from_spectra", "from_sep005", "get_window", "make_recording", "open_recording", "read_frf",
    "read_frf_uff", "read_recording", "read_recording_csv", "read_recording_uff", "select_reference",
    "to_sep005", "window_corrections", "write_frf", "write_frf_uff", "write_recording",
    "write_recording_csv", "write_recording_uff",
]
