"""``hcdamp modal``: natural frequencies and damping ratios of an FRF file (LSCF, half-power, circle fit).

Both forms are the one identification protocol of :mod:`hcdamp.ema.protocol`, the one a
virtual test (``hcdamp simulate``) goes through: without ``--expect`` every mode the
method finds in the band (:func:`hcdamp.ema.protocol.identify_band`); with ``--expect F ...``
one band per expected mode, every method in it, the pole nearest the expected frequency
and the spread between the methods (:func:`hcdamp.ema.protocol.identify_expected`).
"""

import sys
import warnings
from pathlib import Path

from hcdamp.data.errors import InputError, about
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
    p.add_argument("--expect", type=float, nargs="+", default=None, metavar="F",
                   help="expected mode frequencies in Hz: apply the like-for-like protocol (one band per mode, "
                        "half-power, circle and LSCF in it, the pole nearest F; damping_ratio is --method's)")
    p.add_argument("--labels", nargs="+", default=None, metavar="NAME", help="names of the --expect modes")
    p.add_argument("-o", "--output", default=None,
                   help="write the modes: .nc/.h5 (modes schema), .uff/.unv (dataset 55) or .csv")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def run(args):
    """Identify modes of ``args.frf`` and report (and optionally write) them."""
    if args.expect is not None and args.output is not None:
        raise InputError("--expect reports per-mode, per-method damping (JSON or text), not a modes file: drop -o")
    if args.labels is not None and (args.expect is None or len(args.labels) != len(args.expect)):
        raise InputError("--labels needs one name per --expect frequency")
    out = None if args.output is None else check_output(args.output, [args.frf], _OUTPUTS, "modes output")
    path = Path(args.frf)
    if path.suffix.lower() not in _READERS:
        raise InputError(f"{path}: unknown FRF format {path.suffix!r}; expected one of {', '.join(_READERS)}")
    from hcdamp.ema.modes import to_json, write
    from hcdamp.ema.protocol import identify_band
    if _READERS[path.suffix.lower()] == "uff":
        from hcdamp.ema.uff import read_frf_uff as reader
    else:
        from hcdamp.ema.netcdf import read_frf as reader
    with warnings.catch_warnings(record=True) as caught:  # reader warnings (e.g. pyuff's 58b byte count)
        warnings.simplefilter("always")
        frf = reader(path)
    with about(path):  # "band ... holds only 5 usable lines" names the file
        if args.expect is not None:
            status = _expected(frf, args)
        else:
            modes = identify_band(frf, args.method, args.band)
    for w in caught:  # after the identification: on error only the error line is printed
        print(f"hcdamp: warning: {w.message}", file=sys.stderr)
    if args.expect is not None:
        return status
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


def _expected(frf, args):
    """``--expect``: the protocol with expected modes; ``damping_ratio`` is ``--method``'s value."""
    from hcdamp.ema.protocol import PROTOCOL, identify_expected, json_number, mode_record

    ident = identify_expected(frf, args.expect, args.labels, band=args.band, n_bootstrap=40)
    modes = []
    for k, f in enumerate(args.expect):
        rec = mode_record(ident, k)
        ci = ident["damping_ratio_ci"].sel(estimator=args.method).values[k]
        z = rec["damping_by_estimator"][args.method]
        modes.append({"label": str(ident["label"].values[k]), "expected_frequency_hz": float(f),
                      "frequency_hz": rec["frequency_by_estimator"][args.method], "damping_ratio": z,
                      "damping_ratio_ci": [json_number(v) for v in ci] if z is not None else None,
                      "estimator": args.method, **rec,
                      **({"reason": rec["damping_by_estimator_reason"][args.method]} if z is None else {})})
    if args.json:
        print(_json_dumps({"protocol": PROTOCOL, "method": args.method, "modes": modes}))
        return 0
    for m in modes:
        by = "  ".join(f"{e} {'failed' if v is None else f'{v:.5f}'}" for e, v in m["damping_by_estimator"].items())
        sp = m["identification_spread"]
        print(f"{m['label']:>6}  {m['expected_frequency_hz']:9.2f} Hz  {by}  spread "
              + ("-" if sp is None else f"{sp:.5f} ({100 * m['identification_spread_relative']:.0f}%)"))
        for e, why in m["damping_by_estimator_reason"].items():
            print(f"hcdamp modal: {m['label']} {e}: {why}", file=sys.stderr)
    return 0
