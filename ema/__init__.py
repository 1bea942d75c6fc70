"""ema: recordings, FRF estimation and modal identification.

What a script needs (loaded on first use, :mod:`hcdamp.data._lazy`, so that ``import
hcdamp.ema.modal`` does not pay for the FFT, file-format and CSV stacks behind the recording
functions: about 1 s of imports, pyfftw with dask, pyuff, pandas):

- recordings: :func:`read_recording` (any format by suffix), :func:`make_recording`,
  :func:`check_recording`, :func:`convert_units`, :func:`select_reference`, the writers of each format;
- FRFs: :func:`estimate_frf` (Welch H1/H2/Hv or sine dwell), :func:`estimate_dwell_frf`,
  :func:`read_frf`, :func:`write_frf`, :func:`read_frf_uff`, :func:`write_frf_uff`;
- modal identification: :func:`identify` (LSCF, half-power, circle fit, with intervals),
  :func:`identify_band`, :func:`identify_expected`;
- modes files: :mod:`modes` (``modes.read``, ``modes.write``: NetCDF, UFF 55, CSV);
- test geometry: :func:`read_nodes_uff`, :func:`read_sensors_uff`.
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "": ["modes"],
    "csvio": ["read_recording_csv", "write_recording_csv"],
    "dwell": ["estimate_dwell_frf", "read_schedule_csv"],
    "frf": ["check_frf", "estimate_frf", "frf_from_segments", "frf_from_spectra"],
    "io": ["read_recording"],
    "modal": ["identify", "stabilization_diagram"],
    "netcdf": ["open_recording", "read_frf", "write_frf", "write_recording"],
    "protocol": ["identify_band", "identify_expected"],
    "recording": ["G", "check_recording", "convert_units", "make_recording", "select_reference"],
    "sep005": ["from_sep005", "to_sep005"],
    "spectra": ["get_window", "window_corrections"],
    "uff": ["read_frf_uff", "read_recording_uff", "write_frf_uff", "write_recording_uff"],
    "uff_geometry": ["read_nodes_uff", "read_sensors_uff"],
})
