"""``hcdamp study tradeoff|stability|representation``: speed vs accuracy, where methods break, L1 variants.

* ``tradeoff``: EMA damping error vs CPU time over FRF resolution and overlap, per method
  (part ``ema``); expansion MAC error vs CPU time per method (``expansion``); the
  simulator's L0 and L1 (points per side, frequency step) damping error vs CPU (``simulator``).
* ``stability``: EMA damping error vs Δf/(ζf) with :data:`hcdamp.ema.modal.RESOLUTION` marked
  (``ema``); EMA damping error vs noise and vs the separation of two modes
  (``ema-maps``); EMS MAC vs the gap to the pinned spectrum with
  :data:`hcdamp.expansion.diagnostics.MIN_PINNED_GAP` marked (``expansion``); DEM restitution
  error vs dt with the engine's step limit marked (``dem``).
* ``representation``: L1 damping vs acting cells at Table 5's fills, the acting cells
  matching each mode, and the error against the experiment.
* ``hypotheses``: pre-registered readings of the paper's inputs (H0 today, H1 0.5 g RMS, H2 1/7
  of the mass acting, ...), each scored against Table 5 with several damping estimators.

Every part writes ``<study>_<part>.json`` and ``.png`` into the output folder (``-`` in a
part's name becomes ``_``); ``--json`` prints one document: the part's, or ``{part: document}``
when several parts run.  Heavy
modules are imported inside :func:`run` so that ``hcdamp --help`` stays fast.
"""

import sys
from pathlib import Path

from hcdamp.data.atomic import atomic_path
from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import EMA_METHODS as _EMA_METHODS
from hcdamp.validation.outputs import check_output_folder
from hcdamp.validation.progress import add_progress_options, wanted

#: Parts of each study (all by default).
PARTS = {"tradeoff": ("ema", "expansion", "simulator"), "stability": ("ema", "ema-maps", "expansion", "dem"),
         "representation": ("l1",), "hypotheses": ("l1",)}
#: EMA method names (ema.modal.METHODS, repeated in validation.choices so that argparse needs no ema import).
EMA_METHODS = _EMA_METHODS


def register(subparsers):
    """Add ``hcdamp study``."""
    p = subparsers.add_parser("study", help="studies: speed vs accuracy (tradeoff), where methods break "
                                            "(stability), L1 representation variants")
    p.add_argument("study", choices=tuple(PARTS), help="which study")
    p.add_argument("--part", nargs="+", default=None,
                   help="parts to run (tradeoff: ema expansion simulator; stability: ema ema-maps expansion dem; "
                        "default all)")
    p.add_argument("--quick", action="store_true", help="small grids (tests, a first look)")
    p.add_argument("--ratio", type=float, nargs="+", default=[0.1, 0.2, 0.33, 0.5, 1.0, 2.0],
                   help="stability: resolution ratios Δf/(ζf) (default 0.1 0.2 0.33 0.5 1 2)")
    p.add_argument("--resolution", type=float, nargs="+", default=None, metavar="HZ",
                   help="FRF resolution(s), Hz (tradeoff default 1 0.5 0.25; stability: one value, default 0.5)")
    p.add_argument("--overlap", type=float, nargs="+", default=[0.5, 2 / 3], help="overlaps (default 0.5 0.667)")
    p.add_argument("--methods", default=",".join(EMA_METHODS), help="methods, comma-separated")
    p.add_argument("--duration", type=float, default=60.0, metavar="S", help="sweep length, s (default 60)")
    p.add_argument("--noise", type=float, default=0.02, help="noise, fraction of channel RMS (default 0.02)")
    p.add_argument("--maps", default=None, metavar="DIR",
                   help="hypotheses: folder with H3's maps control.h5 and stiffness-floor.h5 "
                        "(tests/bench/bench_hypotheses_h3.py builds them; without it H3 is not scored)")
    p.add_argument("-o", "--output", default="study", metavar="DIR", help="output folder (default ./study)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    add_progress_options(p)
    p.set_defaults(func=run)


def run(args):
    """Run the study's parts; each writes <study>_<part>.json and .png into the output folder."""
    parts = tuple(args.part or PARTS[args.study])
    unknown = [p for p in parts if p not in PARTS[args.study]]
    if unknown:
        raise InputError(f"unknown part(s) {unknown} of {args.study}; choose from {', '.join(PARTS[args.study])}")
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    bad = [m for m in methods if m not in EMA_METHODS]
    if bad or not methods:
        raise InputError(f"unknown method(s) {bad}; choose from {', '.join(EMA_METHODS)}")
    check_output_folder(args.output, names=[f"{args.study}_{p.replace('-', '_')}.{ext}" for p in parts
                                            for ext in ("json", "png")], what="study folder")
    if args.study == "tradeoff" and "ema" in parts:
        _check_ema_tradeoff(args)
    if args.study == "stability" and "ema" in parts:
        _check_ema_stability(args)
    docs = {}
    for part in parts:
        docs[part] = _RUNNERS[args.study, part](args, methods)
    if args.json:
        print(_json_dumps(docs if len(docs) > 1 else next(iter(docs.values()))))
    return 0


def _write(out, name, doc, fig):
    """Write name.json and name.png into `out` atomically; return their paths."""
    with atomic_path(out / f"{name}.json") as tmp:
        tmp.write_text(_json_dumps(doc, indent=1))
    with atomic_path(out / f"{name}.png") as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    return out / f"{name}.json", out / f"{name}.png"


def _bar(total, desc, args):
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, file=sys.stderr, disable=not wanted(args))

    def step(label):
        bar.set_postfix_str(label)
        bar.update(1)

    return bar, step


def _say(args, text):
    """Human output: stdout, or stderr when stdout carries the JSON document."""
    print(text, file=sys.stderr if args.json else sys.stdout)


def _publish(args, name, doc, fig, lines):
    """Write name.json and name.png (:func:`_write`) and print `lines` with the written paths."""
    paths = _write(Path(args.output), name, doc, fig)
    _say(args, "\n".join(lines + [f"written: {paths[0]}, {paths[1]}"]))


def _check_ema_tradeoff(args):
    args.resolution = args.resolution or ([1.0] if args.quick else [1.0, 0.5, 0.25])
    if any(r <= 0 for r in args.resolution) or any(not 0 <= o < 1 for o in args.overlap):
        raise InputError("resolutions must be > 0 Hz and overlaps in [0, 1)")
    if not (args.duration > 0 and args.noise >= 0):
        raise InputError("the sweep duration must be > 0 s and the noise >= 0")


def _check_ema_stability(args):
    resolution = args.resolution or [0.5]
    if any(r <= 0 for r in args.ratio) or len(resolution) != 1 or resolution[0] <= 0:
        raise InputError("stability: ratios must be > 0 and one --resolution > 0 Hz is used")


def _ema_tradeoff(args, methods):
    from hcdamp.validation.studies.tradeoff import ema_tradeoff, tradeoff_figure

    overlaps = args.overlap[:1] if args.quick else args.overlap
    duration = min(args.duration, 20.0) if args.quick else args.duration
    bar, step = _bar(len(args.resolution) * len(overlaps) * (1 + len(methods)), "tradeoff ema", args)
    try:
        ds = ema_tradeoff(args.resolution, overlaps, methods, duration_s=duration, noise=args.noise,
                          progress=step)
    finally:
        bar.close()
    cases = [{"method": str(m), "resolution_hz": float(r), "overlap": round(float(o), 4), "cpu_s": round(float(c), 4),
              "damping_error": float(e), "found": int(f), "pareto": bool(p), "warning": str(w)}
             for m, r, o, c, e, f, p, w in zip(*(ds[k].values for k in ("method", "resolution_hz", "overlap", "cpu_s",
                                                                         "damping_error", "found", "pareto",
                                                                         "warning")))]
    doc = {"study": "tradeoff", "part": "ema", **{k: v for k, v in ds.attrs.items()}, "cases": cases}
    lines = [f"{'method':>10} {'Δf Hz':>6} {'overlap':>7} {'CPU s':>7} {'ζ error %':>9} {'found':>5} pareto"]
    lines += [f"{c['method']:>10} {c['resolution_hz']:6.2f} {c['overlap']:7.3f} {c['cpu_s']:7.3f} "
              f"{100 * c['damping_error']:9.2f} {c['found']:5d} {'*' if c['pareto'] else ''}" for c in cases]
    _publish(args, "tradeoff_ema", doc, tradeoff_figure(ds), lines)
    return doc


def _ema_stability(args, methods):
    from hcdamp.validation.studies.stability import resolution_map, stability_figure

    resolution = (args.resolution or [0.5])[0]
    ratios = args.ratio[::2] if args.quick and len(args.ratio) > 2 else args.ratio
    bar, step = _bar(len(ratios), "stability ema", args)
    try:
        ds = resolution_map(ratios, methods, resolution_hz=resolution, noise=args.noise, progress=step)
    finally:
        bar.close()
    cases = [{"ratio": float(r), "damping_ratio": float(ds["damping_ratio"].values[i]), "method": str(m),
              "damping_error": float(ds["damping_error"].values[i, j]), "warned": bool(ds["warned"].values[i, j]),
              "threshold": float(ds["threshold"].values[j])}
             for i, r in enumerate(ds["ratio"].values) for j, m in enumerate(ds["method"].values)]
    doc = {"study": "stability", "part": "ema resolution", **ds.attrs, "cases": cases}
    lines = [f"{'Δf/(ζf)':>8} {'method':>10} {'ζ error %':>9} warned (threshold)"]
    lines += [f"{c['ratio']:8.3g} {c['method']:>10} {100 * c['damping_error']:9.2f} "
              f"{'yes' if c['warned'] else 'no '} ({c['threshold']:.3g})" for c in cases]
    _publish(args, "stability_ema", doc, stability_figure(ds), lines)
    return doc


def _ema_maps(args, methods):
    from hcdamp.validation.studies.ema_maps import ema_maps_figure, noise_map, separation_map

    noise = (0.005, 0.05, 0.2) if args.quick else (0.005, 0.02, 0.05, 0.1, 0.2)
    separation = (1.5, 3.0, 6.0) if args.quick else (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0, 10.0)
    bar, step = _bar(len(noise) + len(separation), "stability ema-maps", args)
    try:
        nm = noise_map(noise, methods, seeds=(0, 1) if args.quick else (0, 1, 2), progress=step)
        sm = separation_map(separation, methods, progress=step)
    finally:
        bar.close()
    noise_cases = [{"noise": float(n), "method": str(m), "median_error": float(nm["median_error"].values[i, j]),
                    "max_error": float(nm["max_error"].values[i, j]),
                    "warned_fraction": float(nm["warned_fraction"].values[i, j])}
                   for i, n in enumerate(nm["noise"].values) for j, m in enumerate(nm["method"].values)]
    sep_cases = [{"separation": float(v), "method": str(m), "damping_error": float(sm["damping_error"].values[i, j]),
                  "found": int(sm["found"].values[i, j]), "close_warning": bool(sm["warned"].values[i, j]),
                  "any_warning": bool(sm["any_warning"].values[i, j])}
                 for i, v in enumerate(sm["separation"].values) for j, m in enumerate(sm["method"].values)]
    doc = {"study": "stability", "part": "ema noise and separation", "noise_map": {**nm.attrs, "cases": noise_cases},
           "separation_map": {**sm.attrs, "cases": sep_cases}}
    lines = [f"{'noise %':>7} {'method':>10} {'median ζ err %':>14} {'worst %':>7} warned"]
    lines += [f"{100 * c['noise']:7.2g} {c['method']:>10} {100 * c['median_error']:14.2f} {100 * c['max_error']:7.2f} "
              f"{c['warned_fraction']:.0%}" for c in noise_cases]
    lines += [f"{'sep/ζf':>7} {'method':>10} {'mean ζ err %':>14} {'found':>5} close-warning any-warning"]
    lines += [f"{c['separation']:7.3g} {c['method']:>10} {100 * c['damping_error']:14.2f} {c['found']:5d} "
              f"{'yes' if c['close_warning'] else 'no':>13} {'yes' if c['any_warning'] else 'no'}" for c in sep_cases]
    _publish(args, "stability_ema_maps", doc, ema_maps_figure(nm, sm), lines)
    return doc


def _expansion_stability(args, methods):
    from hcdamp.validation.studies.expansion_stability import pinned_gap_figure, pinned_gap_map

    modes = (1, 2) if args.quick else (1, 2, 3, 4)
    bar, step = _bar(len(modes), "stability expansion", args)
    try:
        ds = pinned_gap_map(modes, n_gaps=6 if args.quick else 10, progress=step)
    finally:
        bar.close()
    cases = [{"mode": int(k), "fe_frequency_hz": float(ds["fe_frequency"].values[i]),
              "pinned_frequency_hz": float(ds["pinned_frequency"].values[i]),
              "frequency_hz": float(ds["frequency"].values[i, j]), "gap": float(ds["gap"].values[i, j]),
              "mac": float(ds["mac"].values[i, j]), "noise_gain": float(ds["noise_gain"].values[i, j]),
              "warned": bool(ds["warned"].values[i, j])}
             for i, k in enumerate(ds["mode"].values) for j in range(ds.sizes["step"])]
    doc = {"study": "stability", "part": "expansion pinned gap", **ds.attrs, "cases": cases}
    lines = [f"{'mode':>4} {'f Hz':>7} {'f_p Hz':>7} {'gap %':>7} {'MAC':>6} "
             f"warned (threshold {ds.attrs['threshold']:g})"]
    lines += [f"{c['mode']:4d} {c['frequency_hz']:7.1f} {c['pinned_frequency_hz']:7.1f} {100 * c['gap']:7.2f} "
              f"{c['mac']:6.3f} {'yes' if c['warned'] else 'no'}" for c in cases]
    _publish(args, "stability_expansion", doc, pinned_gap_figure(ds), lines)
    return doc


def _dem_stability(args, methods):
    from hcdamp.validation.studies.dem_stability import restitution_figure, restitution_map

    factors = (0.3, 1.0, 2.0, 5.0) if args.quick else (0.1, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0)
    bar, step = _bar(2, "stability dem", args)
    try:
        ds = restitution_map(factors, progress=step)
    finally:
        bar.close()
    cases = [{"speed_m_s": float(v), "dt_factor": float(a), "dt_s": float(ds["dt"].values[i, j]),
              "error": float(ds["error"].values[i, j]), "mean_error": float(ds["mean_error"].values[i, j]),
              "refused": bool(ds["refused"].values[i, j]), "limit_s": float(ds["limit"].values[i])}
             for i, v in enumerate(ds["speed"].values) for j, a in enumerate(ds["dt_factor"].values)]
    doc = {"study": "stability", "part": "dem time step", **ds.attrs, "cases": cases}
    lines = [f"{'v m/s':>6} {'dt/limit':>8} {'dt us':>7} {'error %':>8} refused"]
    lines += [f"{c['speed_m_s']:6.2g} {c['dt_factor']:8.2g} {1e6 * c['dt_s']:7.3g} {100 * c['error']:8.2f} "
              f"{'yes' if c['refused'] else 'no'}" for c in cases]
    _publish(args, "stability_dem", doc, restitution_figure(ds), lines)
    return doc


def _expansion_tradeoff(args, methods):
    from hcdamp.validation.studies.expansion_tradeoff import expansion_tradeoff, expansion_tradeoff_figure

    ds = expansion_tradeoff(n_modes=4 if args.quick else 6, repeats=1 if args.quick else 3)
    cases = [{"method": str(m), "cpu_s": round(float(ds["cpu_s"].values[i]), 4),
              "mac_error": float(ds["mac_error"].values[i]), "min_mac": float(ds["min_mac"].values[i]),
              "warnings": int(ds["warnings"].values[i]), "used": str(ds["used"].values[i]),
              "pareto": bool(ds["pareto"].values[i])} for i, m in enumerate(ds["method"].values)]
    doc = {"study": "tradeoff", "part": "expansion", **ds.attrs, "cases": cases}
    lines = [f"{'method':>7} {'CPU s':>7} {'1-MAC':>8} {'min MAC':>7} warned used pareto"]
    lines += [f"{c['method']:>7} {c['cpu_s']:7.3f} {c['mac_error']:8.4f} {c['min_mac']:7.3f} {c['warnings']:6d} "
              f"{c['used']} {'*' if c['pareto'] else ''}" for c in cases]
    _publish(args, "tradeoff_expansion", doc, expansion_tradeoff_figure(ds), lines)
    return doc


def _simulator_tradeoff(args, methods):
    import numpy as np

    from hcdamp.validation.studies.simulator_tradeoff import (simulator_tradeoff, simulator_tradeoff_figure,
                                                       simulator_tradeoff_runs)

    ds = simulator_tradeoff(n_sides=(2, 4) if args.quick else (2, 3, 4),
                            resolutions=(1.0,) if args.quick else (1.0, 0.5),
                            repeats=1 if args.quick else 3, l2="quick" if args.quick else "full",
                            cache_dir=Path(args.output) / "l2_cases")
    cases = [{"level": str(ds["level"].values[i]), "n_side": int(ds["n_side"].values[i]),
              "resolution_hz": (None if np.isnan(ds["resolution_hz"].values[i])
                                else float(ds["resolution_hz"].values[i])),
              "cpu_s": round(float(ds["cpu_s"].values[i]), 4),
              "damping": {lab: float(v) for lab, v in zip(ds["label"].values, ds["damping"].values[i])},
              "error_vs_exp": float(ds["error_vs_exp"].values[i]),
              "error_vs_reference": float(ds["error_vs_reference"].values[i]),
              "pareto": bool(ds["pareto"].values[i]), "pareto_reference": bool(ds["pareto_reference"].values[i])}
             for i in range(ds.sizes["case"])]
    doc = {"study": "tradeoff", "part": "simulator", **ds.attrs,
           "exp": {lab: float(v) for lab, v in zip(ds["label"].values, ds["exp"].values)}, "cases": cases,
           "l2_runs": simulator_tradeoff_runs(ds)}
    lines = [f"{'level':>5} {'pts':>5} {'Δf Hz':>6} {'CPU s':>6} {'err vs exp %':>12} {'vs ref %':>8} "
             "pareto (exp, ref)"]
    lines += [f"{c['level']:>5} {c['n_side'] or '-':>5} {'-' if c['resolution_hz'] is None else c['resolution_hz']:>6} "
              f"{c['cpu_s']:6.3f} "
              f"{100 * c['error_vs_exp']:12.1f} {100 * c['error_vs_reference']:8.2f} "
              f"{'*' if c['pareto'] else ' '}{'*' if c['pareto_reference'] else ' '}" for c in cases]
    _publish(args, "tradeoff_simulator", doc, simulator_tradeoff_figure(ds),
             lines + [f"reference: {ds.attrs['reference']}"])
    return doc


def _representation(args, methods):
    from hcdamp.validation.studies.representation import (EXPERIMENT_FILLS, acting_cells_sweep, match_acting_cells,
                                                   paper_error, paper_setup)
    from hcdamp.validation.studies.representation_figure import representation_doc, representation_figure

    cells = (0, 350, 2400) if args.quick else (0, 100, 175, 250, 350, 500, 700, 1000, 1400, 1800, 2400)
    setup = paper_setup(resolution_hz=1.0 if args.quick else 0.5)
    sweep = acting_cells_sweep(setup, fills=EXPERIMENT_FILLS, acting_cells=cells)
    match = match_acting_cells(sweep)
    err = paper_error(sweep, over=("fill", "mode"))
    doc = representation_doc(sweep, match, err)
    lines = [f"{'cells':>6} {'mean |err| %':>12} {'max |err| %':>11}   (L1 vs Table 5 experiment, fills "
             f"{', '.join(f'{f:g}' for f in EXPERIMENT_FILLS)})"]
    lines += [f"{r['acting_cells']:6.0f} {100 * r['mean_abs_error']:12.1f} {100 * r['max_abs_error']:11.1f}"
              for r in doc["errors"]]
    lines += ["matching acting cells per mode (fill: " + ", ".join(m["label"] for m in doc["match"][:4]) + ")"]
    for fill in EXPERIMENT_FILLS:
        row = [m for m in doc["match"] if m["fill"] == fill]
        lines.append(f"  {fill:5.3f}: " + ", ".join("-" if m["acting_cells"] is None else f"{m['acting_cells']:.0f}"
                                                    for m in row))
    _publish(args, "representation_l1", doc, representation_figure(sweep), lines)
    return doc


def _hypotheses(args, methods):
    from hcdamp.dem.coupling.surrogate import PAPER_FILLS
    from hcdamp.validation.studies.hypotheses import HYPOTHESES, H3_FILL, hypothesis_table, score_hypotheses
    from hcdamp.validation.studies.hypotheses_report import hypotheses_doc, hypotheses_figure, hypotheses_lines
    from hcdamp.validation.studies.representation import EXPERIMENT_FILLS, paper_setup

    maps = None
    if args.maps is not None:
        from hcdamp.dem.coupling.surrogate import read_map

        folder = Path(args.maps)
        maps = {}
        for name in ("control", "stiffness-floor"):
            path = folder / f"{name}.h5"
            if not path.is_file():
                raise InputError(f"{path}: no such map (tests/bench/bench_hypotheses_h3.py builds it)")
            maps[name] = {round(H3_FILL, 6): read_map(path)}
    setup = paper_setup(resolution_hz=1.0 if args.quick else 0.5)
    hyps = list(HYPOTHESES.values())
    fills = EXPERIMENT_FILLS if args.quick else PAPER_FILLS
    runs = sum(len([f for f in fills if h.fills is None or any(abs(f - g) < 1e-6 for g in h.fills)])
               for h in hyps if h.contact == "shipped" or maps is not None)
    bar, step = _bar(runs, "hypotheses", args)
    try:
        ds = score_hypotheses(setup, hyps, fills=fills, maps=maps, progress=step)
    finally:
        bar.close()
    table = hypothesis_table(ds)
    doc = hypotheses_doc(ds, table, hyps)
    _publish(args, "hypotheses_l1", doc, hypotheses_figure(table), hypotheses_lines(doc))
    return doc


_RUNNERS = {("tradeoff", "ema"): _ema_tradeoff, ("tradeoff", "expansion"): _expansion_tradeoff,
            ("tradeoff", "simulator"): _simulator_tradeoff,
            ("stability", "ema"): _ema_stability, ("stability", "ema-maps"): _ema_maps,
            ("stability", "expansion"): _expansion_stability,
            ("stability", "dem"): _dem_stability, ("representation", "l1"): _representation,
            ("hypotheses", "l1"): _hypotheses}
