"""``hcdamp calibrate``: fit declared particle-model parameters to measured damping (:mod:`hcdamp.validation.calibration`).

The forward model is L1 read like a test (default estimator: the protocol's half-power); the
posterior is an exact grid posterior with the unknown scatter marginalised; every
candidate parameterisation (each candidate parameter alone, with ``--pairs`` each pair
too, or the one named by ``--parameters``) is cross-validated by leaving one
configuration out, and the candidate with the lowest cross-validation error is chosen;
the whole procedure, the choice included, is cross-validated too (nested).  ``-o CAL.json`` is what
``hcdamp simulate --fidelity L1 --calibration CAL.json`` reads.
"""

import sys

from hcdamp.validation.choices import CALIBRATION_ESTIMATORS
from hcdamp.validation.outputs import check_output
from hcdamp.validation.progress import add_progress_options, wanted


def register(subparsers):
    p = subparsers.add_parser("calibrate", help="calibrate the L1 particle model on measured damping",
                              description=__doc__.splitlines()[0])
    p.add_argument("--test", metavar="FILE", help="measured damping or FRF files per configuration, TOML or JSON "
                                                  "(docs/formats.md; default: the paper's Table 5 experiment)")
    p.add_argument("--parameters", metavar="NAME[,NAME]",
                   help="fit only these (free_mass_fraction, acting_mass_fraction, dissipation_scale, drive_factor; "
                        "at most two); default: each candidate parameter alone (free_mass_fraction, "
                        "dissipation_scale, drive_factor), chosen by cross-validation")
    p.add_argument("--pairs", action="store_true",
                   help="score every pair of candidate parameters too (about 5x the time)")
    p.add_argument("--estimator", choices=CALIBRATION_ESTIMATORS, default=CALIBRATION_ESTIMATORS[0],
                   help="damping estimator applied to the L1 virtual test (default %(default)s)")
    p.add_argument("--workers", type=int, default=2, help="processes for the forward evaluations (default 2)")
    p.add_argument("-o", "--output", required=True, metavar="CAL.json", help="calibration file to write")
    add_progress_options(p)
    p.set_defaults(func=run)


def _progress(enabled):
    if not enabled:
        return None
    from tqdm import tqdm

    bar = {}

    def step(done, total):
        if "bar" not in bar:
            bar["bar"] = tqdm(total=total, desc="forward evaluations", file=sys.stderr)
        bar["bar"].update(1)
        if done == total:
            bar["bar"].close()
            bar.clear()

    return step


def _pct(x):
    return "   -  " if x is None else f"{100 * x:5.1f}%"


def run(args):
    from hcdamp.data.errors import InputError

    check_output(args.output, [args.test], (".json",), "calibration file")
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    from hcdamp.validation.calibration.calfile import read_test, write_calibration
    from hcdamp.validation.calibration.parameters import parse_parameters
    from hcdamp.validation.calibration.run import calibrate

    names = parse_parameters(args.parameters) if args.parameters else None
    test = read_test(args.test)
    cal = calibrate(test, names, args.estimator, workers=args.workers, progress=_progress(wanted(args)),
                    pairs=args.pairs)
    write_calibration(cal, args.output)
    on = cal["calibrated_on"]
    print(f"calibrated on {on['source']}: {on['n_values']} values at fills "
          f"{', '.join(f'{f:g}' for f in on['fills'])}; estimator {cal['forward_model']['estimator']}")
    print(f"{'candidate':<40} {'CV mean|err|':>12} {'worst fold':>10} {'90% cover':>9} {'in-sample':>9}  posterior median [90%]")
    for c in cal["candidates"]:
        cv = c["cv"]
        post = "; ".join(f"{p['name']} {p['median']:.3g} [{p['interval_90'][0]:.3g}, {p['interval_90'][1]:.3g}]"
                         + ("" if p["constrained"] else " (unconstrained)") for p in c["posterior"])
        mark = "*" if c["name"] == cal["chosen"]["name"] else " "
        print(f"{mark}{c['name']:<39} {_pct(cv['mean_abs_error']):>12} {_pct(cv['worst_fold_mean_abs_error']):>10} "
              f"{_pct(cv['coverage_90']):>9} {_pct(c['in_sample_mean_abs_error']):>9}  {post}")
    print(f"chosen: {cal['chosen']['name']} ({cal['chosen']['reason']}); written to {args.output}")
    nested = cal.get("selection_cv")
    if nested:
        picks = ", ".join(f"{f['held_out_fill']:g}: {f['chosen']}" for f in nested["folds"])
        print(f"the whole procedure, the choice included, cross-validated (each fill held out, the candidate chosen "
              f"on the others): mean |error| {_pct(nested['mean_abs_error'])}, worst fold "
              f"{_pct(nested['worst_fold_mean_abs_error'])}, 90% cover {_pct(nested['coverage_90'])} (chosen: {picks})")
    return 0
