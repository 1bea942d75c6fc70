"""``hcdamp simulate``: the virtual shaker test at fidelity L0, L1 or L2 (:mod:`hcdamp.validation.simulate`).

``-o`` writes the recording (L2) or the FRFs (L0, L1): ``.uff`` / ``.unv`` as UFF 58b,
``.nc`` / ``.nc4`` / ``.h5`` / ``.hdf5`` as NetCDF (another suffix is refused before the run).

Scene overrides on the command line edit the scene's TOML tables before validation:
``--fill`` (every patch), ``--patch=X,Y`` (repeatable; replaces the patches, each like
the scene's first patch or the paper's 250 x 250 mm, 2400 cells), ``--n-rep``,
``--duration`` (simulated seconds of excitation) and ``--excitation KEY=VALUE,...``
(keys of the ``[excitation]`` table; lists with ``/``, e.g.
``kind=stepped-sine,frequencies_hz=150/160/170,dwell_s=0.5``).

Damping like for like (:mod:`hcdamp.validation.likeforlike`): every mode carries
``damping_by_estimator`` (``half-power``, ``circle``, ``lscf`` through the one
identification protocol of :mod:`hcdamp.ema.protocol` on the run's FRFs, and the model's
``linearised`` value), the ``identification_spread``, the peak transmissibilities and the
peak-equivalent damping against the bare plate (the same scene without particles, run at
L0 for L0 and L2, at L1 for L1).  ``damping_ratio`` is the ``--estimator``'s value
(default half-power; for L2 an explicit ``--method`` is the default estimator).
"""

import sys
import time

from hcdamp.data.errors import InputError
from hcdamp.validation.choices import SIMULATE_ESTIMATORS as ESTIMATORS
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import SIMULATE_FIDELITIES as FIDELITIES
from hcdamp.validation.outputs import check_output
from hcdamp.validation.overrides import apply_overrides  # noqa: F401  (re-exported: its home is validation.overrides)
from hcdamp.validation.progress import add_progress_options, wanted

#: Suffixes of ``-o``: UFF 58b (validation.simulate.UFF_SUFFIXES) or NetCDF.
_OUTPUTS = (".uff", ".unv", ".nc", ".nc4", ".h5", ".hdf5")


def register(subparsers):
    p = subparsers.add_parser("simulate", help="virtual shaker test of a scene (L0 | L1 | L2)",
                              description=__doc__.splitlines()[0])
    p.add_argument("scene", nargs="?", help="scene TOML (default: data/scenes/paper_centre.toml)")
    p.add_argument("--fill", type=float, help="fill fraction of every patch in [0, 1] (0 = bare plate)")
    p.add_argument("--patch", action="append", metavar="X,Y", help="patch centre in m (repeatable; write --patch=X,Y)")
    p.add_argument("--fidelity", choices=FIDELITIES, default="L0",
                   help="L0 | L1 | L2, or auto: the cheapest level whose validity limits hold (JSON 'plan' says why)")
    p.add_argument("--excitation", metavar="KEY=VALUE,...", help="override [excitation] keys")
    p.add_argument("--duration", type=float, help="simulated seconds of excitation (settling excluded)")
    p.add_argument("--n-rep", help="representative cells per patch (an integer or 'auto')")
    p.add_argument("--resolution", type=float, default=0.5, help="FRF line spacing, Hz (default 0.5)")
    p.add_argument("--harmonics", type=int, choices=(1, 2), default=None,
                   help="L1: 2 adds the cells' second harmonic (two-harmonic maps; shipped for 50, 75 and 86.1%% fill)")
    p.add_argument("--method", choices=("lscf", "half-power", "circle"), default=None,
                   help="L2 modal identification method that finds the modes (default lscf); given, it is also "
                        "L2's default --estimator")
    p.add_argument("--estimator", choices=ESTIMATORS, default=None,
                   help="what each mode's damping_ratio reports (default half-power, the source paper's method; "
                        "every estimator is in damping_by_estimator)")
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


def damping_like_for_like(d, scene, fidelity, modes, data, resolution_hz, estimator=None):
    """The run's modes with every estimator's damping, the spread and the peak transmissibilities.

    The bare plate is the same scene dict with no particles (``fill`` 0), run at L1 for an
    L1 run and at L0 otherwise (linear either way; L0 takes any excitation); a scene with
    no particles is its own bare plate.  See :func:`hcdamp.validation.likeforlike.like_for_like`.
    """
    from hcdamp.dem.coupling.scene import scene_from_dict
    from hcdamp.validation.likeforlike import like_for_like_run

    return like_for_like_run(scene, fidelity, modes, data, resolution_hz, estimator,
                             bare_scene=scene_from_dict(apply_overrides(d, fill=0.0)))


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
    modes, data, info = run_fidelity(scene, args.fidelity, resolution_hz=args.resolution,
                                     method=args.method or "lscf", output=args.output, checkpoint=args.checkpoint,
                                     resume=args.resume, progress=wanted(args), harmonics=args.harmonics,
                                     source=args.scene or "default scene", checkpoint_every_s=args.checkpoint_every)
    fidelity = info["plan"]["fidelity"]  # the level run (`auto` resolved by the plan)
    estimator = args.estimator or (args.method if fidelity == "L2" else None)
    modes = damping_like_for_like(d, scene, fidelity, modes, data, args.resolution, estimator)
    from hcdamp.validation.likeforlike import protocol_json

    if cal is not None:
        from hcdamp.validation.calibration.run import apply_to_modes

        info["calibration"] = apply_to_modes(modes, scene, cal, args.calibration)
    out = {"fidelity": fidelity, "modes": modes, "cpu_s": time.process_time() - t0, **info,
           "protocol": protocol_json(estimator)}
    if args.json:
        print(_json_dumps(out))
    else:
        for m in modes:
            z = m["damping_ratio"]
            ci = m.get("damping_ratio_interval")
            z = ("failed: " + m.get("reason", "")) if z is None else f"{z:.4f}"
            print(f"{m.get('label', '?'):>6}  {m['frequency_hz']:9.2f} Hz  zeta ({m.get('estimator', '?')}) = {z}"
                  + (f" [{ci[0]:.4f}, {ci[1]:.4f}]" if ci else ""))
        print(f"particle mass {out['particle_mass_kg']:.4f} kg, cpu {out['cpu_s']:.1f} s", file=sys.stderr)
        if info["plan"]["requested"] == "auto":
            print(f"fidelity {info['plan']['fidelity']} (auto): {info['plan']['reason']}", file=sys.stderr)
    return 0
