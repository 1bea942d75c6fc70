"""``hcdamp expand``: measured mode shapes at the sensors onto every DOF of an FE model."""

import json
import sys
from pathlib import Path

from hcdamp.data.errors import InputError
from hcdamp.validation.choices import EXPANSION_METHODS as METHODS
from hcdamp.validation.outputs import check_output

#: Suffixes of the expanded-modes output (NetCDF).
_OUTPUTS = (".nc", ".nc4", ".h5", ".hdf5")


def register(subparsers):
    """Add ``hcdamp expand``."""
    p = subparsers.add_parser("expand", help="expand measured modes onto an FE model (EMS, SEREP, static, auto)")
    p.add_argument("modes", metavar="MODES", help="modes file: .nc/.h5 (modes schema), .uff/.unv (dataset 55) or .csv")
    p.add_argument("--model", required=True, metavar="MODEL",
                   help='folder with M.mtx, K.mtx, dofs.csv; an ANSYS .full file; or "builtin"')
    p.add_argument("--sensors", required=True, metavar="SENSORS",
                   help="sensor CSV name,x,y[,direction] or name,node; or a .uff/.unv with node coordinates "
                        "(15/2411) and the 58 response DOFs")
    p.add_argument("--method", choices=METHODS, default="auto", help="expansion method (default auto)")
    p.add_argument("--mesh", default=None, help='mesh of the "builtin" model, NXxNY (default: the plate default)')
    p.add_argument("--noise", type=float, default=0.02, help="relative sensor noise for the regularised fallback")
    p.add_argument("-o", "--output", default=None, help="expanded modes, NetCDF (.nc)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=run)


def read_modes(path):
    """Read measured modes from NetCDF, UFF 55 or CSV (by extension), validated (:func:`hcdamp.ema.modes.read`)."""
    from hcdamp.ema.modes import read

    path = Path(path)
    if not path.is_file():
        raise InputError(f"modes file {path} not found")
    return read(path)


def read_model(spec, mesh=None):
    """Return (FEModel, clamped outline or None) for a model folder, .full file or "builtin"."""
    from hcdamp.dem.plate import DEFAULT_MESH, build_plate, read_ansys_full, read_matrix_market

    if spec == "builtin":
        plate = build_plate(mesh=mesh or DEFAULT_MESH)
        L, W = plate.props.length_m, plate.props.width_m
        return plate.fe, (-L / 2, L / 2, -W / 2, W / 2)
    path = Path(spec)
    if path.suffix.lower() == ".full":
        if not path.is_file():
            raise InputError(f"ANSYS file {path} not found")
        return read_ansys_full(path), None
    if not path.exists():
        raise InputError(f"model {spec!r} not found: give a folder with M.mtx, K.mtx, dofs.csv, a .full file or builtin")
    return read_matrix_market(path), None


def _aliasing(result, i):
    """Per-mode spatial-aliasing summary, or None where no FE modes were computed (EMS-only runs)."""
    import numpy as np

    if "alias_mac" not in result or not np.isfinite(result["alias_mac"].values[i]):
        return None
    return {"paired_fe_hz": float(result["paired_fe_frequency"].values[i]),
            "max_auto_mac": float(result["alias_mac"].values[i]),
            "partner_hz": float(result["alias_partner_frequency"].values[i])}


def to_json(result):
    """The CLI's JSON document of an expansion result (keys of the CLI contract, docs/cli.md)."""
    import numpy as np

    def num(v):
        return float(v) if np.isfinite(v) else None

    modes = [
        {
            "frequency_hz": float(result["frequency"].values[i]),
            "method_used": str(result["method_used"].values[i]),
            "noise_gain": num(result["noise_gain"].values[i]),
            "gap": num(result["gap"].values[i]),
            "warning": str(result["warning"].values[i]) or None,
            "aliasing": _aliasing(result, i),
        }
        for i in range(result.sizes["mode"])
    ]
    return {"method": result.attrs["method"], "modes": modes}


def run(args):
    """Run ``hcdamp expand``."""
    if args.output:
        check_output(args.output, [args.modes, args.sensors, args.model], _OUTPUTS, "expanded modes output")
    from hcdamp.data.atomic import write_netcdf
    from hcdamp.ema.modes import select_directions
    from hcdamp.ema.uff_geometry import read_sensors_uff, select_out_of_plane
    from hcdamp.expansion.expand import expand
    from hcdamp.expansion.sensors import map_sensors, read_sensor_table

    modes = read_modes(args.modes)
    sensors_path = Path(args.sensors)
    if not sensors_path.is_file():
        raise InputError(f"sensor file {sensors_path} not found")
    if sensors_path.suffix.lower() in (".uff", ".unv"):  # geometry (15/2411) and the 58 response DOFs
        sensors = read_sensors_uff(sensors_path)
        sensors, dropped = select_out_of_plane(sensors)
        if "assumed" in sensors.attrs.get("length_units", ""):
            print(f"hcdamp: note: {sensors_path}: no units dataset 164, coordinates read as metres", file=sys.stderr)
        if dropped:
            print(f"hcdamp: note: {sensors_path}: {len(dropped)} sensor(s) not along Z left out "
                  f"(the plate model reads out-of-plane motion): {', '.join(dropped[:6])}"
                  + (" ..." if len(dropped) > 6 else ""), file=sys.stderr)
    else:
        sensors = read_sensor_table(sensors_path.read_text(), source=str(sensors_path))
    if "direction" in modes.coords and any(str(d) not in ("+Z", "-Z", "Z") for d in modes["direction"].values):
        modes, dropped = select_directions(modes, ("+Z", "-Z", "Z"))
        print(f"hcdamp: note: {args.modes}: {len(dropped)} in-plane or rotation DOF(s) of the shapes left out",
              file=sys.stderr)
    model, outline = read_model(args.model, args.mesh)
    smap = map_sensors(model.dofs, sensors, outline=outline)
    result = expand(model, smap, modes, method=args.method, noise=args.noise)
    for i in range(result.sizes["mode"]):
        f, used = float(result["frequency"].values[i]), str(result["method_used"].values[i])
        if str(result["warning"].values[i]):
            print(f"hcdamp: warning: mode {i + 1} ({f:.1f} Hz): {result['warning'].values[i]}", file=sys.stderr)
        if args.method == "auto" and used != "ems":
            print(f"hcdamp: mode {i + 1} ({f:.1f} Hz): {used}: {result['reason'].values[i]}", file=sys.stderr)
    if args.output:
        write_netcdf(result, args.output)
    if args.json:
        print(json.dumps(to_json(result)))
    else:
        for m in to_json(result)["modes"]:
            print(f"{m['frequency_hz']:10.2f} Hz  {m['method_used']:<12} noise gain {m['noise_gain'] or float('nan'):.3g}"
                  f"  gap {100 * (m['gap'] if m['gap'] is not None else float('nan')):+.1f}%  {m['warning'] or ''}")
    return 0
