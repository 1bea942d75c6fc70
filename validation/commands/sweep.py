"""``hcdamp sweep``: parameter studies (fill x patch layout x fidelity) on dask.distributed."""

import json
import sys

from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import SIMULATE_ESTIMATORS as ESTIMATORS
from hcdamp.validation.choices import SWEEP_FIDELITIES as FIDELITIES
from hcdamp.validation.outputs import check_output_folder
from hcdamp.validation.progress import add_progress_options, wanted


def _layout(text):
    """``"X,Y"`` or ``"X,Y;X,Y"`` (m) -> tuple of centres."""
    centres = []
    for part in text.split(";"):
        try:
            x, y = (float(v) for v in part.split(","))
        except ValueError:
            raise InputError(f"--patch takes X,Y in metres (several patches: X,Y;X,Y), got {text!r}") from None
        centres.append((x, y))
    return tuple(centres)


def _mode(r, k, estimator):
    """One mode of a combined case as JSON (NaN -> null); L1 adds its linearised damping.

    The like-for-like keys of ``hcdamp simulate --json``'s modes (``damping_by_estimator``, the
    spread, the peak transmissibilities, ...: :mod:`hcdamp.validation.likeforlike`) come from the
    case's ``likeforlike`` record; a mode the run did not find has its estimators null.
    ``damping_ratio`` and ``estimator`` follow `estimator` (``reason`` when it gave no number).
    """
    label = str(r.label.values[k])
    out = {"label": label}
    for key, name in (("frequency", "frequency_hz"), ("damping_ratio", "damping_ratio"),
                      ("damping_ratio_hb", "damping_ratio_hb")):
        if key in r:
            v = float(r[key].values[k])
            out[name] = v if v == v else None
    record = json.loads(str(r.likeforlike.values)) if "likeforlike" in r.coords and str(r.likeforlike.values) else {}
    lfl = next((m for m in record.get("modes", []) if m.get("label") == label), None)
    if lfl is not None:
        out.update({key: v for key, v in lfl.items()
                    if key not in ("label", "frequency_hz", "damping_ratio", "reason", "estimator")})
        out["estimator"] = estimator
        if out.get("damping_ratio") is None:
            out["reason"] = lfl["damping_by_estimator_reason"].get(estimator, "no finite estimate")
    elif "damping_by_estimator" in r:
        why = "the run found no mode with this label"
        out["damping_by_estimator"] = {str(e): None for e in r.estimator.values}
        out["damping_by_estimator_reason"] = {str(e): why for e in r.estimator.values}
        out["estimator"], out["reason"] = estimator, why
    return out


def register(subparsers):
    """Add ``hcdamp sweep``."""
    p = subparsers.add_parser("sweep", help="parameter study on dask.distributed, one file per case")
    p.add_argument("scene", help="base scene TOML (its first patch is the template)")
    p.add_argument("--fill", type=float, nargs="+", required=True, help="fill fractions in [0, 1]")
    p.add_argument("--patch", action="append", default=None, metavar="X,Y[;X,Y]",
                   help="a patch layout (centres in m; write --patch=X,Y), repeatable; default: the scene's")
    p.add_argument("--fidelity", nargs="+", default=["L1"], choices=FIDELITIES, help="levels (default L1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask scheduler address (default: a LocalCluster on this machine)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("-o", "--output", default="sweep", help="folder of the case files and sweep.nc")
    p.add_argument("--estimator", choices=ESTIMATORS, default=None,
                   help="what each mode's damping_ratio reports (default half-power, the source paper's method; "
                        "every estimator is in damping_by_estimator)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    add_progress_options(p)
    p.set_defaults(func=run)


def run(args):
    check_output_folder(args.output, names=("sweep.nc",), inputs=[args.scene], what="sweep folder")
    from hcdamp.dem.coupling.scene import load_scene, particles_per_cell
    from hcdamp.validation.sweep import run_sweep

    for f in args.fill:
        particles_per_cell(f)
    if args.workers < 1:
        raise InputError(f"--workers must be a positive integer, got {args.workers}")
    layouts = [_layout(t) for t in args.patch] if args.patch else [()]
    scene = load_scene(args.scene)
    if not scene.patches and any(layouts):
        raise InputError("the scene has no [[patch]] to use as the template of --patch layouts")
    ds = run_sweep(scene, args.fill, layouts, args.output, fidelities=args.fidelity, scheduler=args.scheduler,
                   n_workers=args.workers,
                   progress=wanted(args) and not args.json, estimator=args.estimator)
    if args.json:
        cases = []
        for c in range(ds.sizes["case"]):
            r = ds.isel(case=c)
            cases.append({
                "name": str(r.case.values), "fidelity": str(r.fidelity.values),
                "fill_fraction": float(r.fill_fraction), "patches": json.loads(str(r.layout.values)),
                "particle_mass_kg": float(r.particle_mass_kg), "cpu_s": float(r.cpu_s),
                "modes": [_mode(r, k, ds.attrs["estimator"]) for k in range(r.sizes["mode"])],
            })
        from hcdamp.validation.likeforlike import protocol_json

        print(_json_dumps({"cases": cases, "ran": int(ds.attrs["ran"]), "skipped": int(ds.attrs["skipped"]),
                          "output": f"{args.output}/sweep.nc", "protocol": protocol_json(args.estimator)}))
    else:
        print(f"{ds.sizes['case']} cases ({ds.attrs['ran']} run, {ds.attrs['skipped']} resumed) -> "
              f"{args.output}/sweep.nc", file=sys.stderr)
    return 0
