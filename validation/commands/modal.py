"""``hcdamp modal``: natural frequencies and damping ratios of an FRF file (LSCF, half-power, circle fit)."""

import sys
import warnings
from pathlib import Path

from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import EMA_METHODS as METHODS
from hcdamp.validation.outputs import check_output

#: FRF suffix -> format (readers are imported in :func:`run`: ``hcdamp --help`` stays light).
_READERS = {".nc": "netcdf", ".nc4": "netcdf", ".h5": "netcdf", ".hdf5": "netcdf", ".uff": "uff", ".unv": "uff"}
_OUTPUTS = (".nc", ".h5", ".uff", ".unv", ".csv")


def register(subparsers):
    """Add ``hcdamp modal``."""
    p = subparsers.add_parser("modal", help="modal identification of an FRF file (LSCF, half-power, circle fit)")
    p.add_argument("frf", metavar="FRF", help="FRF file: .nc/.h5 (FRF schema) or .uff/.unv (dataset 58)")
    p.add_argument("--method", default="lscf", choices=METHODS, help="identification method (default lscf)")
    p.add_argument("--band", type=float, nargs=2, default=None, metavar=("FMIN", "FMAX"),
                   help="frequency band in Hz (default: the whole FRF without the 0 Hz line and the unexcited "
                        "lines at its ends; what was left out is reported)")
    p.add_argument("-o", "--output", default=None,
                   help="write the modes: .nc/.h5 (modes schema), .uff/.unv (dataset 55) or .csv")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def run(args):
    """Identify modes of ``args.frf`` and report (and optionally write) them."""
    out = None if args.output is None else check_output(args.output, [args.frf], _OUTPUTS, "modes output")
    path = Path(args.frf)
    if path.suffix.lower() not in _READERS:
        raise InputError(f"{path}: unknown FRF format {path.suffix!r}; expected one of {', '.join(_READERS)}")
    from hcdamp.ema.modal import identify
    from hcdamp.ema.modes import to_json, write
    if _READERS[path.suffix.lower()] == "uff":
        from hcdamp.ema.uff import read_frf_uff as reader
    else:
        from hcdamp.ema.netcdf import read_frf as reader
    with warnings.catch_warnings(record=True) as caught:  # reader warnings (e.g. pyuff's 58b byte count)
        warnings.simplefilter("always")
        frf = reader(path)
    for w in caught:
        print(f"hcdamp: warning: {w.message}", file=sys.stderr)
    modes = identify(frf, args.method, args.band)
    if out is not None:
        write(modes, out)
    doc = to_json(modes)
    if args.json:
        print(_json_dumps(doc))
    else:
        for m in doc["modes"]:
            if m["damping_ratio"] is None:  # a failed estimate is no number
                print(f"{m['frequency_hz']:10.3f} Hz  zeta failed: {m['reason'] or m['warning']}")
                continue
            lo, hi = m["damping_ratio_ci"] or (float("nan"), float("nan"))
            print(f"{m['frequency_hz']:10.3f} Hz  zeta {m['damping_ratio']:.5f} [{lo:.5f}, {hi:.5f}]"
                  + (f"  WARNING: {m['warning']}" if m["warning"] else ""))
    if doc.get("band_note"):
        print(f"hcdamp modal: band {doc['band_hz'][0]:g}-{doc['band_hz'][1]:g} Hz: {doc['band_note']}", file=sys.stderr)
    for m in doc["modes"]:
        if m["warning"]:
            print(f"hcdamp modal: {m['frequency_hz']:.1f} Hz: {m['warning']}", file=sys.stderr)
    return 0
