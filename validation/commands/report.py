"""``hcdamp report``: a test (recording or FRF) against a model, as a self-contained HTML + PDF report."""

import shlex
import sys

from hcdamp.validation.choices import EMA_METHODS as METHODS
from hcdamp.validation.outputs import check_output_folder
from hcdamp.validation.progress import add_progress_options, wanted


def register(subparsers):
    """Add ``hcdamp report``."""
    p = subparsers.add_parser("report", help="test-vs-model correlation report (self-contained HTML + PDF)")
    p.add_argument("--test", required=True, metavar="RECORDING_OR_FRF",
                   help="recording (.uff/.unv 58/58b, .nc/.h5, .csv) or FRF dataset (.nc/.h5, .uff/.unv 58/58b)")
    p.add_argument("--model", default="builtin", metavar="SCENE_OR_FE",
                   help="'builtin' (the paper's scene), a scene .toml, or a folder with M.mtx, K.mtx, dofs.csv")
    p.add_argument("--fidelity", default="L0", choices=("L0", "L1", "auto"),
                   help="scene model fidelity (default L0; auto: the plan's choice of L0/L1, its reason in the report)")
    p.add_argument("--modes", nargs="+", default=(), metavar="MODES",
                   help="identified modes files (modes.nc) to use instead of identifying")
    p.add_argument("--methods", default=",".join(METHODS),
                   help=f"identification methods, comma-separated (default {','.join(METHODS)})")
    p.add_argument("--band", type=float, nargs=2, default=(100.0, 990.0), metavar=("FMIN", "FMAX"),
                   help="identification band, Hz (default 100 990)")
    p.add_argument("--resolution", type=float, default=0.5, help="FRF line spacing, Hz (default 0.5)")
    p.add_argument("--expansion", default="auto", choices=("auto", "ems", "serep", "static"),
                   help="expansion method (default auto)")
    p.add_argument("--sensors", default=None, metavar="CSV",
                   help="sensor table name,x,y, or .uff/.unv geometry (default: the scene's)")
    p.add_argument("-o", "--output", default="report", metavar="DIR", help="report folder (default ./report)")
    p.add_argument("--calibration", metavar="CAL.json",
                   help="add the calibrated damping (hcdamp calibrate) of the scene model beside the test's")
    add_progress_options(p)
    p.set_defaults(func=run)


def run(args):
    """Write the report; print the HTML path."""
    check_output_folder(args.output, names=("report.html", "report.pdf", "report.json"),
                        inputs=[args.test, args.model, args.sensors, args.calibration, *args.modes], what="report folder")
    from hcdamp.data import read_sensors_csv
    from hcdamp.validation.pipeline import Settings, report_from_files

    cal = None
    if args.calibration:
        from hcdamp.validation.calibration.calfile import read_calibration

        cal = read_calibration(args.calibration)

    show = wanted(args)
    settings = Settings(resolution_hz=args.resolution, band_hz=tuple(args.band),
                        methods=tuple(m.strip() for m in args.methods.split(",") if m.strip()),
                        expansion=args.expansion)
    sensors = None
    if args.sensors is not None:
        if str(args.sensors).lower().endswith((".uff", ".unv")):  # UFF geometry and 58 response DOFs
            from hcdamp.ema.uff_geometry import read_sensors_uff, select_out_of_plane

            sensors = select_out_of_plane(read_sensors_uff(args.sensors))[0]
        else:
            with open(args.sensors, encoding="utf-8") as fh:
                sensors = read_sensors_csv(fh.read(), source=args.sensors)
    bars = []  # created at the first stage, so bad input prints only its one error line

    def step(label):
        if not show:
            return
        if not bars:
            from tqdm import tqdm

            bars.append(tqdm(desc="report", file=sys.stderr, bar_format="{desc}: {n_fmt} [{elapsed}] {postfix}"))
        bars[0].set_postfix_str(label)
        bars[0].update(1)

    try:
        res = report_from_files(args.test, args.model, args.output, settings, fidelity=args.fidelity,
                                modes_paths=args.modes, sensors=sensors,
                                command="hcdamp " + shlex.join(sys.argv[1:]) if sys.argv[1:2] == ["report"]
                                else "hcdamp report " + shlex.join(["--test", args.test, "--model", args.model,
                                                                    "-o", args.output]),
                                progress=step, calibration=cal)
    finally:
        for bar in bars:
            bar.close()
    print(f"report: {res['html']}")
    print(f"pdf:    {res['pdf']}")
    return 0
