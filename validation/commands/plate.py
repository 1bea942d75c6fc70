"""``hcdamp plate``: modes, model updating and FE export of the built-in sandwich plate.

:mod:`hcdamp.dem.plate` is imported when a subcommand runs, not when the parser is built.
"""

import contextlib
import re
import sys
import warnings

from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.outputs import check_output_folder

_LABEL = re.compile(r"\(\s*(\d+)\s*,\s*(\d+)\s*\)")


def _floats(text, what):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise InputError(f"{what} is empty")
    return values


def _labels(text):
    labels = [f"({m},{n})" for m, n in _LABEL.findall(text)]
    if not labels or _LABEL.sub("", text).replace(",", "").strip():
        raise InputError(f"labels must look like (1,1),(3,1),..., got {text!r}")
    return labels


def _add_model_options(p):
    p.add_argument("--mesh", default=None, help="elements NXxNY along L x W (default: dem.plate.DEFAULT_MESH, 112x104)")
    p.add_argument(
        "--edge-stiffness",
        type=float,
        default=None,
        metavar="K",
        help="edge rotational springs, N m/rad per m (default: clamped edges)",
    )


def register(subparsers):
    """Add ``hcdamp plate modes|update|export``."""
    plate = subparsers.add_parser("plate", help="the built-in MITC4 sandwich plate model")
    sub = plate.add_subparsers(dest="plate_command", required=True)

    p = sub.add_parser("modes", help="natural frequencies, (m,n) labels and base-excitation participation")
    _add_model_options(p)
    p.add_argument("--count", type=int, default=12, help="number of modes (default 12)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=run_modes)

    p = sub.add_parser("update", help="fit G_xz, G_yz, E_f (edge stiffness) to measured frequencies")
    _add_model_options(p)
    p.add_argument("--measured", required=True, help="measured frequencies, Hz, comma-separated")
    p.add_argument("--labels", default=None, help="their (m,n) labels, e.g. (1,1),(3,1) (default: Table 3's)")
    p.add_argument("--params", default="gxz,gyz,ef", help="parameters to fit among gxz, gyz, ef, kr")
    p.add_argument("--bounds-factor", type=float, default=4.0, help="parameters stay within [p0/f, p0*f]")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=run_update)

    p = sub.add_parser("export", help="write M.mtx, K.mtx, dofs.csv (free DOFs) into a folder")
    p.add_argument("folder", help="destination folder")
    _add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=run_export)


@contextlib.contextmanager
def _warnings_to_stderr():
    """Report the model's warnings as one ``hcdamp: warning:`` line each on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for w in caught:
        print(f"hcdamp: warning: {w.message}", file=sys.stderr)


def _plate(args):
    from hcdamp.dem.plate import DEFAULT_MESH, build_plate

    return build_plate(mesh=args.mesh or DEFAULT_MESH, edge_rotational_stiffness=args.edge_stiffness)


def run_modes(args):
    """Print the plate's lowest modes."""
    from hcdamp.dem.plate import solve_modes

    plate = _plate(args)
    with _warnings_to_stderr():
        ds = solve_modes(plate, count=args.count)
    modes = [
        {
            "index": int(k),
            "frequency_hz": float(f),
            "label": str(lab),
            "participation": float(g),
            "effective_mass_fraction": float(e),
        }
        for k, f, lab, g, e in zip(
            ds.mode.values,
            ds.frequency.values,
            ds.label.values,
            ds.participation.values,
            ds.effective_mass_fraction.values,
        )
    ]
    out = {
        "mass_kg": ds.attrs["mass_kg"],
        "dofs": ds.attrs["n_dofs"],
        "mesh": ds.attrs["mesh"],
        "boundary": ds.attrs["boundary"],
        "modes": modes,
    }
    if args.json:
        print(_json_dumps(out))
        return 0
    print(f"plate {out['mesh']} MITC4, {out['boundary']}: mass {out['mass_kg']:.4f} kg, {out['dofs']} free DOFs")
    print(" mode  frequency_hz  label   Gamma^2/M")
    for m in modes:
        print(f"{m['index']:5d}  {m['frequency_hz']:12.2f}  {m['label']:6s}  {m['effective_mass_fraction']:9.4f}")
    return 0


def run_update(args):
    """Fit the chosen parameters and print residuals and parameter changes."""
    from hcdamp.data import load_bare_modes
    from hcdamp.dem.plate import DEFAULT_MESH, update_plate

    measured = _floats(args.measured, "--measured")
    if args.labels is None:
        table = load_bare_modes()
        if len(measured) != table.sizes["mode"]:
            raise InputError(f"give --labels for {len(measured)} frequencies (Table 3's labels fit only 4)")
        labels = [str(s) for s in table.label.values]
    else:
        labels = _labels(args.labels)
    params = tuple(p.strip() for p in args.params.split(",") if p.strip())
    with _warnings_to_stderr():
        r = update_plate(
            measured,
            labels,
            params=params,
            mesh=args.mesh or DEFAULT_MESH,
            edge_rotational_stiffness=args.edge_stiffness,
            bounds_factor=args.bounds_factor,
        )
    f, p = r.frequencies, r.parameters
    out = {
        "mesh": f.attrs["mesh"],
        "success": r.success,
        "evaluations": r.iterations,
        "max_abs_residual": float(abs(f.residual).max()),
        "modes": [
            {
                "label": str(lab),
                "measured_hz": float(f.measured[k]),
                "initial_hz": float(f.initial[k]),
                "fitted_hz": float(f.fitted[k]),
                "initial_residual": float(f.initial_residual[k]),
                "residual": float(f.residual[k]),
            }
            for k, lab in enumerate(f.target.values)
        ],
        "params": [
            {
                "name": str(name),
                "initial": float(p.initial[k]),
                "fitted": float(p.fitted[k]),
                "change": float(p.change[k]),
                "units": str(p.units.values[k]),
                "at_bound": bool(p.at_bound[k]),
            }
            for k, name in enumerate(p.parameter.values)
        ],
    }
    if args.json:
        print(_json_dumps(out))
        return 0
    print(" label   measured   initial    fitted  residual")
    for m in out["modes"]:
        print(
            f" {m['label']:6s} {m['measured_hz']:9.2f} {m['initial_hz']:9.2f} {m['fitted_hz']:9.2f}"
            f" {m['residual']:+9.2%}"
        )
    print(" param        initial         fitted   change")
    for q in out["params"]:
        flag = "  (at bound)" if q["at_bound"] else ""
        print(f" {q['name']:5s} {q['initial']:14.5g} {q['fitted']:14.5g} {q['change']:+8.2%} {q['units']}{flag}")
    return 0


def run_export(args):
    """Write the plate's free-DOF M, K and DOF table as MatrixMarket files."""
    check_output_folder(args.folder, what="export folder")
    from hcdamp.dem.plate import write_matrix_market

    plate = _plate(args)
    folder = write_matrix_market(plate.fe, args.folder)
    out = {
        "folder": str(folder),
        "files": ["M.mtx", "K.mtx", "dofs.csv"],
        "dofs": int(plate.free.size),
        "mesh": plate.mesh.spec,
    }
    if args.json:
        print(_json_dumps(out))
    else:
        print(f"wrote {folder}/M.mtx, K.mtx, dofs.csv ({out['dofs']} free DOFs, mesh {out['mesh']})")
    return 0
