"""``hcdamp frf``: FRFs of a recording: transmissibilities (base-acceleration reference) or
accelerance / mobility / receptance (force reference), by Welch averaging or per sine dwell."""

import sys
import warnings

from hcdamp.data.errors import InputError, about
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import FRF_ESTIMATORS as ESTIMATORS
from hcdamp.validation.choices import FRF_TYPES as TYPES
from hcdamp.validation.outputs import check_output

#: Output suffix -> format (the writer is imported in :func:`run`: ``hcdamp --help`` stays light).
_OUTPUTS = {".nc": "netcdf", ".nc4": "netcdf", ".h5": "netcdf", ".hdf5": "netcdf", ".uff": "uff", ".unv": "uff"}


def register(subparsers):
    """Add ``hcdamp frf``."""
    p = subparsers.add_parser("frf", help="FRFs of a recording: transmissibility, accelerance, mobility, "
                                          "receptance (H1, H2, Hv, coherence; or per sine dwell)")
    p.add_argument("recording", metavar="RECORDING",
                   help="recording: .uff/.unv (58/58b), .nc/.h5 (recording schema), or .csv with header "
                        "'time [s],NAME [UNIT],...', UNIT g, m/s2, mm/s2, in/s2, N, kN or lbf (no unit = g)")
    p.add_argument("-o", "--output", default="frf.nc",
                   help="output file: .nc/.h5 (FRF schema) or .uff/.unv (dataset 58) (default frf.nc)")
    p.add_argument("--reference", default=None, metavar="NAME",
                   help="reference channel name or node; comma-separated for several "
                        "(default: the is_reference channel, else 'base'/'ref*')")
    p.add_argument("--resolution", type=float, default=0.5, help="line spacing in Hz (default 0.5)")
    p.add_argument("--window", default="hann", help="window (default hann)")
    p.add_argument("--overlap", type=float, default=2 / 3, help="segment overlap fraction (default 0.667)")
    p.add_argument("--estimator", default="H1", choices=ESTIMATORS, help="FRF estimator (default H1)")
    p.add_argument("--band", type=float, nargs=2, default=None, metavar=("FMIN", "FMAX"),
                   help="keep only this band, Hz (default 0 to fs/2)")
    p.add_argument("--frf-type", default=None, choices=list(TYPES),
                   help="FRF to estimate: transmissibility (g/g, default for an acceleration reference), "
                        "accelerance ((m/s2)/N, default for a force reference), mobility ((m/s)/N) or "
                        "receptance (m/N)")
    p.add_argument("--method", default=None, choices=("welch", "sine-dwell"),
                   help="Welch averaging, or the first harmonic per sine dwell (default: sine-dwell when the "
                        "recording carries a dwell schedule or --dwells is given, else welch)")
    p.add_argument("--dwells", default=None, metavar="FILE.csv",
                   help="sine-dwell schedule: CSV with columns frequency_hz,start_s,duration_s "
                        "(s from the recording's first sample); without it and without the recording's dwell "
                        "attrs, --method sine-dwell detects the dwells from the reference's zero crossings")
    p.add_argument("--settle-fraction", type=float, default=None,
                   help="sine dwell: share of each dwell discarded as transient (default 0.5)")
    p.add_argument("--settle-cycles", type=float, default=None,
                   help="sine dwell: cycles discarded as transient at the start of each dwell, instead of a share")
    p.add_argument("--json", action="store_true", help="print one JSON summary on stdout")
    p.set_defaults(func=run)


def run(args):
    """Estimate FRFs of ``args.recording`` and write them to ``args.output``."""
    out = check_output(args.output, [args.recording], _OUTPUTS, "FRF output")
    from hcdamp.ema.frf import estimate_frf
    from hcdamp.ema.io import read_recording
    if _OUTPUTS[out.suffix.lower()] == "uff":
        from functools import partial

        from hcdamp.ema.uff import write_frf_uff

        writer = partial(write_frf_uff, coherence=True)  # as .nc keeps it: `hcdamp modal` needs it
    else:
        from hcdamp.ema.netcdf import write_frf as writer
    reference = None if args.reference is None else [r for r in args.reference.split(",") if r.strip()]
    if args.settle_fraction is not None and args.settle_cycles is not None:
        raise InputError("give --settle-fraction or --settle-cycles, not both")
    if args.dwells is not None:
        from hcdamp.ema.dwell import read_schedule_csv

        dwells = read_schedule_csv(args.dwells)
    else:
        dwells = None
    rec = read_recording(args.recording)
    try:
        with warnings.catch_warnings(record=True) as caught, about(args.recording):  # the error line names it
            warnings.simplefilter("always")
            ds = estimate_frf(rec, reference, resolution=args.resolution, window=args.window,
                              overlap=args.overlap, estimator=args.estimator, band=args.band,
                              frf_type=args.frf_type, method=args.method, dwells=dwells,
                              settle_fraction=args.settle_fraction, settle_cycles=args.settle_cycles)
    finally:
        rec.close()
    for w in caught:
        print(f"hcdamp: warning: {w.message}", file=sys.stderr)
    writer(ds, out)
    summary = {
        "output": str(out),
        "estimator": ds.attrs["estimator"],
        "references": [str(r) for r in ds["reference"].values],
        "responses": [str(r) for r in ds["response"].values],
        "lines": int(ds.sizes["frequency"]),
        "resolution_hz": float(ds.attrs["resolution"]) if "resolution" in ds.attrs else None,
        "n_averages": int(ds.attrs["n_averages"]),
        "units": ds.attrs["units"],
        "function": ds.attrs["function"],
        "unit_conversion": ds.attrs.get("unit_conversion", ""),
    }
    if args.json:
        print(_json_dumps(summary))
    elif summary["resolution_hz"] is None:
        print(f"wrote {out}: {summary['function']} ({summary['units']}) of {len(summary['responses'])} responses "
              f"to {', '.join(summary['references'])}, {summary['lines']} sine dwells, at least "
              f"{summary['n_averages']} cycles each", file=sys.stderr)
    else:
        print(f"wrote {out}: {summary['estimator']} {summary['function']} ({summary['units']}) of "
              f"{len(summary['responses'])} responses to {', '.join(summary['references'])}, {summary['lines']} "
              f"lines at {summary['resolution_hz']:g} Hz, {summary['n_averages']} averages", file=sys.stderr)
    return 0
