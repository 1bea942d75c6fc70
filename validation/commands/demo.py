"""``hcdamp demo``: the paper's test simulated, processed, correlated and reported, end to end."""

import sys

from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import DEMO_NOISE as NOISE
from hcdamp.validation.outputs import check_output_folder
from hcdamp.validation.progress import add_progress_options, wanted


def register(subparsers):
    """Add ``hcdamp demo``."""
    p = subparsers.add_parser("demo", help="virtual test of the paper's plate (centre patch, 75%%) -> EMA -> "
                                           "expansion -> correlation -> report")
    p.add_argument("--out", default="hcdamp-out", metavar="DIR", help="output folder (default ./hcdamp-out)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="sweep duration in s (default: the scene's, 99 s at 10 Hz/s)")
    p.add_argument("--noise", type=float, default=NOISE,
                   help=f"measurement noise as a fraction of channel RMS (default {NOISE})")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON summary on stdout")
    add_progress_options(p)
    p.set_defaults(func=run)


def run(args):
    """Run the demo; print the report path (or a JSON summary)."""
    check_output_folder(args.out, names=("report.html", "report.pdf", "report.json"), what="demo folder")
    from hcdamp.validation.demo import run_demo

    res = run_demo(args.out, duration_s=args.duration, noise=args.noise, seed=args.seed, progress=wanted(args))
    table = res["table"]
    primary = table.attrs["primary_method"]
    if args.json:
        print(_json_dumps({
            "report": str(res["report"]), "pdf": str(res["pdf"]), "fidelity": res["fidelity"],
            "recording": [str(res["recording_nc"]), str(res["recording_uff"])], "reused": res["reused"],
            "wall_s": round(res["wall_s"], 2),
            "modes": [{"frequency_hz": float(f), "damping_ratio": float(z), "model_label": str(lab)}
                      for f, z, lab in zip(table["frequency"].sel({"method": primary}).values,
                                           table["damping_ratio"].sel({"method": primary}).values,
                                           table["model_label"].values)],
        }))
    else:
        print(f"virtual test: {res['fidelity']}; reused from cache: {', '.join(res['reused']) or 'nothing'}; "
              f"{res['wall_s']:.0f} s", file=sys.stderr)
        print(f"report: {res['report']}")
        print(f"pdf:    {res['pdf']}")
    return 0
