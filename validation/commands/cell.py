"""``hcdamp cell``: honeycomb cells of damping particles under harmonic vertical motion."""

import math

from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.choices import CONTACT_MODELS
from hcdamp.validation.progress import add_progress_options, wanted


def register(subparsers):
    """Add the ``cell`` subcommand."""
    p = subparsers.add_parser(
        "cell", help="dissipated power and describing function of particle-filled cells under harmonic motion")
    p.add_argument("--fill", type=float, required=True, help="fill fraction in (0, 1]: N = round(36 F) spheres")
    p.add_argument("--frequency", type=float, required=True, help="frequency of the wall motion (Hz)")
    p.add_argument("--accel", type=float, required=True, help="peak acceleration (g)")
    p.add_argument("--duration", type=float, default=1.0, help="measured vibration time per cell (s, default 1)")
    p.add_argument("--cells", type=int, default=8, help="independent cells (default 8)")
    p.add_argument("--contact", choices=CONTACT_MODELS, default="mindlin", help="tangential contact model")
    p.add_argument("--dt", type=float, default=1e-6, help="time step (s, default 1e-6)")
    p.add_argument("--warmup", type=int, default=5, help="warm-up cycles before measuring (default 5)")
    p.add_argument("--seed", type=int, default=0, help="packing seed")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    add_progress_options(p)
    p.set_defaults(func=run)


def _finite(v):
    return v if math.isfinite(v) else None


def run(args):
    """Run the cells and print the result (JSON with ``--json``)."""
    from hcdamp.dem.particles.response import cell_response

    if args.warmup < 0:
        raise InputError(f"warm-up cycles must be >= 0, got {args.warmup}")
    ds = cell_response(args.fill, args.frequency, args.accel, duration_s=args.duration, cells=args.cells,
                       contact=args.contact, dt=args.dt, warmup_cycles=args.warmup, seed=args.seed,
                       progress=wanted(args))
    out = {k: _finite(float(ds[k])) for k in (
        "power_w", "power_dissipated_w", "power_normal_damping_w", "power_friction_w", "power_particle_particle_w",
        "power_particle_wall_w", "equivalent_mass_kg", "equivalent_damping_n_s_per_m", "energy_balance_error",
        "particle_steps_per_s", "max_overlap_ratio")}
    out["power_ci_w"] = [_finite(float(v)) for v in ds.power_ci_w.values]
    for k in ("particles_per_cell", "particle_mass_kg", "cells", "cycles", "ci_samples", "warmup_s", "duration_s",
              "dt_s", "contact", "frequency_hz", "accel_g", "threads"):
        out[k] = ds.attrs[k]
    if args.json:
        print(_json_dumps(out))
    else:
        lo, hi = out["power_ci_w"]
        print(f"{out['particles_per_cell']} particles/cell, {out['cells']} cells x {out['cycles']} cycles: "
              f"power {out['power_w'] * 1e6:.3g} uW (95% CI {lo * 1e6 if lo is not None else float('nan'):.3g}"
              f"-{hi * 1e6 if hi is not None else float('nan'):.3g}), "
              f"m_eq {out['equivalent_mass_kg'] * 1e3:.4g} g, c_eq {out['equivalent_damping_n_s_per_m']:.4g} N s/m, "
              f"{out['particle_steps_per_s'] / 1e6:.3g} M particle-steps/s")
    return 0
