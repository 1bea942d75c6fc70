"""``hcdamp simulate``: the virtual shaker test at fidelity L0, L1 or L2 (:mod:`hcdamp.validation.simulate`).

``-o`` writes the recording (L2) or the FRFs (L0, L1): ``.uff`` / ``.unv`` as UFF 58b,
``.nc`` / ``.nc4`` / ``.h5`` / ``.hdf5`` as NetCDF (another suffix is refused before the run).

Scene overrides on the command line edit the scene's TOML tables before validation:
``--fill`` (every patch), ``--patch=X,Y`` (repeatable; replaces the patches, each like
the scene's first patch or the paper's 250 x 250 mm, 2400 cells), ``--n-rep``,
``--duration`` (simulated seconds of excitation) and ``--excitation KEY=VALUE,...``
(keys of the ``[excitation]`` table; lists with ``/``, e.g.
``kind=stepped-sine,frequencies_hz=150/160/170,dwell_s=0.5``).
"""

import json
import sys
import time

from hcdamp.data.errors import InputError
from hcdamp.validation.choices import SIMULATE_FIDELITIES as FIDELITIES
from hcdamp.validation.outputs import check_output
from hcdamp.validation.progress import add_progress_options, wanted

#: Suffixes of ``-o``: UFF 58b (validation.simulate.UFF_SUFFIXES) or NetCDF.
_OUTPUTS = (".uff", ".unv", ".nc", ".nc4", ".h5", ".hdf5")
_TIMING_KEYS = ("rate_hz_per_s", "rate_oct_per_min", "duration_s")


def register(subparsers):
    p = subparsers.add_parser("simulate", help="virtual shaker test of a scene (L0 | L1 | L2)",
                              description=__doc__.splitlines()[0])
    p.add_argument("scene", nargs="?", help="scene TOML (default: data/scenes/paper_centre.toml)")
    p.add_argument("--fill", type=float, help="fill fraction of every patch in [0, 1] (0 = bare plate)")
    p.add_argument("--patch", action="append", metavar="X,Y", help="patch centre in m (repeatable; write --patch=X,Y)")
    p.add_argument("--fidelity", choices=FIDELITIES, default="L0")
    p.add_argument("--excitation", metavar="KEY=VALUE,...", help="override [excitation] keys")
    p.add_argument("--duration", type=float, help="simulated seconds of excitation (settling excluded)")
    p.add_argument("--n-rep", help="representative cells per patch (an integer or 'auto')")
    p.add_argument("--resolution", type=float, default=0.5, help="FRF line spacing, Hz (default 0.5)")
    p.add_argument("--harmonics", type=int, choices=(1, 2), default=1,
                   help="L1: 2 adds the cells' second harmonic (two-harmonic maps; shipped for 50, 75 and 86.1%% fill)")
    p.add_argument("--method", choices=("lscf", "half-power", "circle"), default="lscf",
                   help="L2 modal identification method (default lscf)")
    p.add_argument("--checkpoint", help="L2 checkpoint file (default: OUT.ckpt.npz next to -o)")
    p.add_argument("--resume", action="store_true", help="continue a killed L2 run from its checkpoint")
    p.add_argument("--checkpoint-every", type=float, metavar="SECONDS",
                   help="L2: wall-clock seconds between checkpoints (default 180)")
    p.add_argument("-o", "--output", help="write the recording (L2) or FRFs (L0, L1): .uff/.unv as UFF 58b, "
                                          "else NetCDF (.nc)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.add_argument("--calibration", metavar="CAL.json",
                   help="L1: calibrated damping (posterior-predictive median and 90%% interval) from hcdamp calibrate")
    add_progress_options(p)
    p.set_defaults(func=run)


def _value(text):
    if "/" in text:
        return [_value(t) for t in text.split("/") if t]
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def _parse_excitation(spec):
    out = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--excitation expects KEY=VALUE pairs separated by commas, got {item!r}")
        out[key.strip()] = _value(value.strip())
    return out


def _centre(text):
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--patch expects X,Y in metres (e.g. --patch=0.47,0), got {text!r}") from None
    return [x, y]


def apply_overrides(d, fill=None, patches=None, n_rep=None, excitation=None, duration=None):
    """Apply command-line overrides to a scene dict (TOML layout of :mod:`hcdamp.dem.coupling.scene`)."""
    d = dict(d)
    plist = [dict(p) for p in d.get("patch", [])]
    if patches is not None:
        template = dict(plist[0]) if plist else {}
        plist = [dict(template, centre_m=_centre(c)) for c in patches]
    if fill is not None:
        if not plist:
            plist = [{"centre_m": [0.0, 0.0]}]
        for p in plist:
            p["fill"] = fill
    if n_rep is not None:
        value = n_rep if n_rep == "auto" else _value(n_rep)
        if not (value == "auto" or isinstance(value, int)):
            raise InputError(f"--n-rep must be an integer or 'auto', got {n_rep!r}")
        for p in plist:
            p["n_rep"] = value
    d["patch"] = plist
    exc = dict(d.get("excitation", {}))
    if excitation is not None:
        new = _parse_excitation(excitation)
        if "kind" in new and new["kind"] != exc.get("kind"):
            exc = {k: v for k, v in exc.items() if k in ("amplitude_g",)}
        if any(k in new for k in _TIMING_KEYS):
            exc = {k: v for k, v in exc.items() if k not in _TIMING_KEYS}
        exc.update(new)
    if duration is not None:
        if exc.get("kind") == "stepped-sine":
            n = len(exc.get("frequencies_hz", [])) or 1
            exc["dwell_s"] = duration / n
        else:
            exc = {k: v for k, v in exc.items() if k not in _TIMING_KEYS}
            exc["duration_s"] = duration
    d["excitation"] = exc
    if "modes" in d and excitation is not None:
        d["modes"] = {k: v for k, v in d["modes"].items() if k != "max_frequency_hz"}
    return d


def _read_calibration(args):
    """The validated ``--calibration`` file (before any work), or None."""
    if not args.calibration:
        return None
    if args.fidelity != "L1":
        raise InputError(f"--calibration applies to --fidelity L1 (the calibrated forward model), not {args.fidelity}")
    from hcdamp.validation.calibration.calfile import read_calibration

    return read_calibration(args.calibration)


def run(args):
    if args.output:
        check_output(args.output, [args.scene, args.checkpoint], _OUTPUTS, "simulate output")
    if args.checkpoint:
        check_output(args.checkpoint, [args.scene], what="checkpoint")
    from hcdamp.dem.coupling.scene import read_scene_dict, scene_from_dict
    from hcdamp.validation.simulate import run_fidelity

    cal = _read_calibration(args)
    t0 = time.process_time()
    d = apply_overrides(read_scene_dict(args.scene), fill=args.fill, patches=args.patch, n_rep=args.n_rep,
                        excitation=args.excitation, duration=args.duration)
    scene = scene_from_dict(d)
    modes, _, info = run_fidelity(scene, args.fidelity, resolution_hz=args.resolution, method=args.method,
                                  output=args.output, checkpoint=args.checkpoint, resume=args.resume,
                                  progress=wanted(args), harmonics=args.harmonics,
                                  source=args.scene or "default scene", checkpoint_every_s=args.checkpoint_every)
    if cal is not None:
        from hcdamp.validation.calibration.run import apply_to_modes

        info["calibration"] = apply_to_modes(modes, scene, cal, args.calibration)
    out = {"fidelity": args.fidelity, "modes": modes, "cpu_s": time.process_time() - t0, **info}
    if args.json:
        print(json.dumps(out))
    else:
        for m in modes:
            z = m["damping_ratio"]
            ci = m.get("damping_ratio_interval")
            print(f"{m.get('label', '?'):>6}  {m['frequency_hz']:9.2f} Hz  zeta = "
                  + ("  none" if z is None else f"{z:.4f}") + (f" [{ci[0]:.4f}, {ci[1]:.4f}]" if ci else ""))
        print(f"particle mass {out['particle_mass_kg']:.4f} kg, cpu {out['cpu_s']:.1f} s", file=sys.stderr)
    return 0
