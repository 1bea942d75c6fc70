"""``hcdamp study tradeoff|stability``: the EMA methods' speed vs accuracy, and where they break.

* ``tradeoff``: damping error vs CPU time over FRF resolution and overlap, per method.
* ``stability``: damping error vs the resolution ratio Δf/(ζf), with the warning
  thresholds of :data:`ema.modal.RESOLUTION` marked.
"""

import json
import sys
from pathlib import Path

from tqdm import tqdm

from data.atomic import atomic_path
from data.errors import InputError
from ema.modal import METHODS
from validation.studies.stability import resolution_map, stability_figure
from validation.studies.tradeoff import ema_tradeoff, tradeoff_figure


def register(subparsers):
    """Add ``hcdamp study``."""
    p = subparsers.add_parser("study", help="EMA studies: speed vs accuracy (tradeoff), where methods break "
                                            "(stability)")
    p.add_argument("study", choices=("tradeoff", "stability"), help="which study")
    p.add_argument("--ratio", type=float, nargs="+", default=[0.1, 0.2, 0.33, 0.5, 1.0, 2.0],
                   help="stability: resolution ratios Δf/(ζf) (default 0.1 0.2 0.33 0.5 1 2)")
    p.add_argument("--resolution", type=float, nargs="+", default=None, metavar="HZ",
                   help="FRF resolution(s), Hz (tradeoff default 1 0.5 0.25; stability: one value, default 0.5)")
    p.add_argument("--overlap", type=float, nargs="+", default=[0.5, 2 / 3], help="overlaps (default 0.5 0.667)")
    p.add_argument("--methods", default=",".join(METHODS), help="methods, comma-separated")
    p.add_argument("--duration", type=float, default=60.0, metavar="S", help="sweep length, s (default 60)")
    p.add_argument("--noise", type=float, default=0.02, help="noise, fraction of channel RMS (default 0.02)")
    p.add_argument("-o", "--output", default="study", metavar="DIR", help="output folder (default ./study)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def run(args):
    """Run the study; write <study>_ema.json and <study>_ema.png into the output folder."""
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise InputError(f"unknown method(s) {unknown}; choose from {', '.join(METHODS)}")
    if args.study == "stability":
        return _stability(args, methods)
    args.resolution = args.resolution or [1.0, 0.5, 0.25]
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


def _stability(args, methods):
    resolution = args.resolution or [0.5]
    if any(r <= 0 for r in args.ratio) or len(resolution) != 1 or resolution[0] <= 0:
        raise InputError("stability: ratios must be > 0 and one --resolution > 0 Hz is used")
    resolution = resolution[0]
    bar = tqdm(total=len(args.ratio), desc="stability", file=sys.stderr)

    def step(label):
        bar.set_postfix_str(label)
        bar.update(1)

    try:
        ds = resolution_map(args.ratio, methods, resolution_hz=resolution, noise=args.noise, progress=step)
    finally:
        bar.close()
    cases = [{"ratio": float(r), "damping_ratio": float(ds["damping_ratio"].values[i]), "method": str(m),
              "damping_error": float(ds["damping_error"].values[i, j]), "warned": bool(ds["warned"].values[i, j]),
              "threshold": float(ds["threshold"].values[j])}
             for i, r in enumerate(ds["ratio"].values) for j, m in enumerate(ds["method"].values)]
    doc = {"study": "stability", "part": "ema resolution", **ds.attrs, "cases": cases}
    out = Path(args.output)
    with atomic_path(out / "stability_ema.json") as tmp:
        tmp.write_text(json.dumps(doc, indent=1))
    with atomic_path(out / "stability_ema.png") as tmp:
        stability_figure(ds).savefig(tmp, format="png", dpi=110)
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"{'Δf/(ζf)':>8} {'method':>10} {'ζ error %':>9} warned (threshold)")
        for c in cases:
            print(f"{c['ratio']:8.3g} {c['method']:>10} {100 * c['damping_error']:9.2f} "
                  f"{'yes' if c['warned'] else 'no '} ({c['threshold']:.3g})")
        print(f"written: {out / 'stability_ema.json'}, {out / 'stability_ema.png'}")
    return 0
