"""``hcdamp surrogate``: build describing-function maps (L1) and compare L1 with Table 5.

``hcdamp surrogate build [--fill F ...] [-o FILE | --ship]`` runs the cell engine on the
map grid and writes one HDF5 map per fill fraction (user cache by default, ``--ship``
into ``data/maps/``); ``--harmonics 2`` builds the two-harmonic maps instead
(:mod:`hcdamp.dem.coupling.second_harmonic`).  ``hcdamp surrogate table5`` runs the harmonic balance of the
paper's centre patch for the six fill fractions (and the two-patch case) and prints the
comparison with Tables 3 and 5.
"""

import sys
import time
from pathlib import Path

from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import CONTACT_MODELS, PAPER_FILLS
from hcdamp.validation.outputs import check_output
from hcdamp.validation.progress import add_progress_options, wanted

#: Suffixes of the map (``build -o``) and of the comparison (``table5 -o``): HDF5 / NetCDF.
_OUTPUTS = (".h5", ".hdf5", ".nc", ".nc4")


def register(subparsers):
    """Add ``hcdamp surrogate build|table5``."""
    top = subparsers.add_parser("surrogate", help="L1 surrogate: describing-function maps and harmonic balance")
    sub = top.add_subparsers(dest="surrogate_command", required=True)

    p = sub.add_parser("build", help="compute describing-function maps with the cell engine")
    p.add_argument("--fill", type=float, nargs="+", default=list(PAPER_FILLS),
                   help="fill fractions in (0, 1] (default: the paper's six)")
    p.add_argument("--material", default="acrylic", help="particle material of Table 2 (default acrylic)")
    p.add_argument("--contact", default="coulomb", choices=CONTACT_MODELS, help="tangential contact model")
    out = p.add_mutually_exclusive_group()
    out.add_argument("-o", "--output", default=None, help="map file (one fill fraction only)")
    out.add_argument("--ship", action="store_true", help="write into the package's data/maps/ folder")
    p.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    p.add_argument("--quick", action="store_true",
                   help="a coarse 5 x 2 grid with 2 cells (tests and demos; not for results)")
    p.add_argument("--harmonics", type=int, choices=(1, 2), default=1,
                   help="2: the two-harmonic maps of L1 --harmonics 2 (9-17 min per fill on 2 cores)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    add_progress_options(p)
    p.set_defaults(func=run_build)

    p = sub.add_parser("table5", help="L1 damping and frequencies beside the paper's Tables 3 and 5")
    p.add_argument("--fill", type=float, nargs="+", default=list(PAPER_FILLS))
    p.add_argument("--mesh", default=None, help="plate mesh NXxNY (default: the scene's)")
    p.add_argument("--points", type=int, default=None, help="representative points per patch side")
    p.add_argument("--two-patch", action="store_true", help="also the centre + (L/3, 0) case at 75%% and 86.1%%")
    p.add_argument("--ema", default="half-power", choices=("half-power", "lscf", "circle", "none"),
                   help="EMA of the L1 FRFs (none: the harmonic balance's linearised damping only)")
    p.add_argument("--ci", action="store_true", help="also solve with the maps' damping CI ends (3x the cost)")
    p.add_argument("--harmonics", type=int, choices=(1, 2), default=1,
                   help="2: with the cells' second harmonic (two-harmonic maps: shipped for 50, 75 and 86.1%% fill)")
    p.add_argument("-o", "--output", default=None, help="write the comparison as NetCDF")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=run_table5)


def quick_grids():
    """The ``--quick`` grids (one- and two-harmonic maps), built when used: dem.coupling is heavy."""
    from hcdamp.dem.coupling import second_harmonic, surrogate

    return (surrogate.MapGrid(accel_g=(0.5, 1.5, 3.0, 6.0, 12.0), frequency_hz=(125.0, 500.0), cells=2,
                              cycles=6, blocks=2, rest_cycles=2, discard_cycles=2),
            second_harmonic.SecondHarmonicGrid(accel_g=(1.0, 2.0), frequency_hz=(400.0, 800.0), ratio=(0.0, 1.0),
                                               phases=3, cells=3, cycles=4, discard_cycles=2, run_in_cycles=8))


def run_build(args):
    if args.output:
        check_output(args.output, suffixes=_OUTPUTS, what="map")
    from hcdamp.dem.coupling import second_harmonic, surrogate

    if args.output and len(args.fill) != 1:
        raise InputError("-o writes one map: give exactly one --fill (or omit -o to write the user cache)")
    if args.workers < 1:
        raise InputError(f"--workers must be a positive integer, got {args.workers}")
    if args.harmonics == 2:
        grid = quick_grids()[1] if args.quick else second_harmonic.DEFAULT_GRID
        builder, writer, filename = second_harmonic.build_map, second_harmonic.write_map, second_harmonic.map_filename_2h
    else:
        grid = quick_grids()[0] if args.quick else surrogate.DEFAULT_GRID
        builder, writer, filename = surrogate.build_map, surrogate.write_map, surrogate.map_filename
    for f in args.fill:
        if surrogate.particles_per_cell(f) == 0:
            raise InputError("fill fraction 0 has no particles: the bare plate needs no map")
    surrogate.particle_mass_kg(args.material)
    if args.ship:
        folder = Path(surrogate.__file__).resolve().parents[2] / "data" / "maps"
    else:
        folder = surrogate.user_cache_dir()
    done = []
    t0 = time.perf_counter()
    for f in args.fill:
        n = surrogate.particles_per_cell(f)
        path = Path(args.output) if args.output else folder / filename(n, args.material, args.contact)
        print(f"hcdamp: building map F = {f:g} ({n} particles per cell) -> {path}", file=sys.stderr)
        ds = builder(f, args.material, args.contact, grid=grid, workers=args.workers,
                     progress=wanted(args) and not args.json)
        writer(ds, path)
        done.append({"fill_fraction": f, "particles_per_cell": n, "path": str(path), "harmonics": args.harmonics,
                     "wall_time_s": ds.attrs["wall_time_s"], "cpu_s": ds.attrs["cpu_s"],
                     "particle_steps": ds.attrs.get("particle_steps")})
    summary = {"maps": done, "wall_time_s": time.perf_counter() - t0, "grid": "quick" if args.quick else "default"}
    if args.json:
        print(_json_dumps(summary))
    else:
        for d in done:
            print(f"F = {d['fill_fraction']:g}: {d['path']} ({d['wall_time_s']:.1f} s)")
    return 0


def run_table5(args):
    if args.output:
        check_output(args.output, suffixes=_OUTPUTS, what="comparison output")
    from hcdamp.validation.sweep import table5_study  # heavy imports only when used

    ds = table5_study(fills=args.fill, mesh=args.mesh, n_side=args.points, two_patch=args.two_patch, ci=args.ci,
                      ema_method=None if args.ema == "none" else args.ema, harmonics=args.harmonics)
    if args.output:
        from hcdamp.data.atomic import write_netcdf

        write_netcdf(ds, args.output)
    doc = ds.attrs["summary_json"]
    if args.json:
        print(doc)
    else:
        print(ds.attrs["summary_text"])
    return 0
