"""``hcdamp study tradeoff``: damping error vs CPU time of the EMA methods over their knobs."""

import json
import sys
from pathlib import Path

from tqdm import tqdm

from data.atomic import atomic_path
from data.errors import InputError
from ema.modal import METHODS
from validation.studies.tradeoff import ema_tradeoff, tradeoff_figure


def register(subparsers):
    """Add ``hcdamp study``."""
    p = subparsers.add_parser("study", help="speed-vs-accuracy study of the EMA methods (tradeoff)")
    p.add_argument("study", choices=("tradeoff",), help="which study")
    p.add_argument("--resolution", type=float, nargs="+", default=[1.0, 0.5, 0.25], metavar="HZ",
                   help="FRF resolutions, Hz (default 1 0.5 0.25)")
    p.add_argument("--overlap", type=float, nargs="+", default=[0.5, 2 / 3], help="overlaps (default 0.5 0.667)")
    p.add_argument("--methods", default=",".join(METHODS), help="methods, comma-separated")
    p.add_argument("--duration", type=float, default=60.0, metavar="S", help="sweep length, s (default 60)")
    p.add_argument("--noise", type=float, default=0.02, help="noise, fraction of channel RMS (default 0.02)")
    p.add_argument("-o", "--output", default="study", metavar="DIR", help="output folder (default ./study)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def run(args):
    """Run the study; write tradeoff_ema.json and tradeoff_ema.png into the output folder."""
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise InputError(f"unknown method(s) {unknown}; choose from {', '.join(METHODS)}")
    if any(r <= 0 for r in args.resolution) or any(not 0 <= o < 1 for o in args.overlap):
        raise InputError("resolutions must be > 0 Hz and overlaps in [0, 1)")
    if not (args.duration > 0 and args.noise >= 0):
        raise InputError("the sweep duration must be > 0 s and the noise >= 0")
    bar = tqdm(total=len(args.resolution) * len(args.overlap) * (1 + len(methods)), desc="tradeoff",
               file=sys.stderr)

    def step(label):
        bar.set_postfix_str(label)
        bar.update(1)

    try:
        ds = ema_tradeoff(args.resolution, args.overlap, methods, duration_s=args.duration, noise=args.noise,
                          progress=step)
    finally:
        bar.close()
    cases = [{"method": str(m), "resolution_hz": float(r), "overlap": round(float(o), 4), "cpu_s": round(float(c), 4),
              "damping_error": float(e), "found": int(f), "pareto": bool(p), "warning": str(w)}
             for m, r, o, c, e, f, p, w in zip(*(ds[k].values for k in ("method", "resolution_hz", "overlap", "cpu_s",
                                                                         "damping_error", "found", "pareto",
                                                                         "warning")))]
    doc = {"study": "tradeoff", "part": "ema", **{k: v for k, v in ds.attrs.items()}, "cases": cases}
    out = Path(args.output)
    with atomic_path(out / "tradeoff_ema.json") as tmp:
        tmp.write_text(json.dumps(doc, indent=1))
    with atomic_path(out / "tradeoff_ema.png") as tmp:
        tradeoff_figure(ds).savefig(tmp, format="png", dpi=110)
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"{'method':>10} {'Δf Hz':>6} {'overlap':>7} {'CPU s':>7} {'ζ error %':>9} {'found':>5} pareto")
        for c in cases:
            print(f"{c['method']:>10} {c['resolution_hz']:6.2f} {c['overlap']:7.3f} {c['cpu_s']:7.3f} "
                  f"{100 * c['damping_error']:9.2f} {c['found']:5d} {'*' if c['pareto'] else ''}")
        print(f"written: {out / 'tradeoff_ema.json'}, {out / 'tradeoff_ema.png'}")
    return 0
