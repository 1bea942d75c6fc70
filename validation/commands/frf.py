"""``hcdamp frf``: FRFs (transmissibilities) of a recording by Welch averaging."""

import json
import sys
import warnings

from validation.choices import FRF_ESTIMATORS as ESTIMATORS
from validation.outputs import check_output

#: Output suffix -> format (the writer is imported in :func:`run`: ``hcdamp --help`` stays light).
_OUTPUTS = {".nc": "netcdf", ".nc4": "netcdf", ".h5": "netcdf", ".hdf5": "netcdf", ".uff": "uff", ".unv": "uff"}


def register(subparsers):
    """Add ``hcdamp frf``."""
    p = subparsers.add_parser("frf", help="FRFs / transmissibilities of a recording (H1, H2, Hv, coherence)")
    p.add_argument("recording", metavar="RECORDING",
                   help="recording: .uff/.unv (58/58b), .nc/.h5 (recording schema), or .csv with header "
                        "'time [s],NAME [g|m/s2],...' (no unit = g)")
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
    p.add_argument("--json", action="store_true", help="print one JSON summary on stdout")
    p.set_defaults(func=run)


def run(args):
    """Estimate FRFs of ``args.recording`` and write them to ``args.output``."""
    out = check_output(args.output, [args.recording], _OUTPUTS, "FRF output")
    from ema.frf import estimate_frf
    from ema.io import read_recording
    if _OUTPUTS[out.suffix.lower()] == "uff":
        from ema.uff import write_frf_uff as writer
    else:
        from ema.netcdf import write_frf as writer
    reference = None if args.reference is None else [r for r in args.reference.split(",") if r.strip()]
    rec = read_recording(args.recording)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = estimate_frf(rec, reference, resolution=args.resolution, window=args.window,
                              overlap=args.overlap, estimator=args.estimator, band=args.band)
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
        "resolution_hz": float(ds.attrs["resolution"]),
        "n_averages": int(ds.attrs["n_averages"]),
        "units": ds.attrs["units"],
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {out}: {summary['estimator']} of {len(summary['responses'])} responses to "
              f"{', '.join(summary['references'])}, {summary['lines']} lines at {summary['resolution_hz']:g} Hz, "
              f"{summary['n_averages']} averages", file=sys.stderr)
    return 0
