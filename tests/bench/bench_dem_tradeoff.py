"""Speed vs accuracy of the cell DEM over the time step and the tangential model (by hand).

For dt in 0.25-5 us and contact in {mindlin, coulomb}: the mean dissipated power of the
reference cell (36 spheres, 160 Hz, 5 g) against the converged reference (mindlin,
0.25 us) and against LIGGGHTS' 42.8 uW (the peer, same scene), the wall-impact
restitution error at 0.1 m/s (deterministic, worst start phase), and the cost in CPU
seconds per simulated cell-second.  Steps above the stable limit run with
``allow_unstable_dt`` to show where the method breaks.  Writes a PNG chart and a
Markdown table.

    python tests/bench/bench_dem_tradeoff.py [--duration 0.5] [--cells 8] [--out tests/bench/out]
"""

import argparse
import json
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hcdamp.data import ContactPair  # noqa: E402
from hcdamp.dem.particles.engine import CellEnsemble, default_contact  # noqa: E402
from hcdamp.dem.particles.response import cell_response  # noqa: E402

DTS = (0.25e-6, 0.5e-6, 1e-6, 2e-6, 3e-6, 5e-6)
LIGGGHTS_UW = 42.8


def restitution_error(dt, tangential, speed=0.1, phases=8):
    """Worst relative restitution error of a wall impact over start phases within a step."""
    contact = default_contact(tangential, pw=ContactPair(0.14, 0.7))
    pos = np.zeros((phases, 1, 3))
    pos[:, 0, 2] = -25.4e-3 / 2 + 1e-3 + speed * dt * (5 + np.arange(phases) / phases)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ens = CellEnsemble(1, phases, contact=contact, dt=dt, gravity=0.0, positions=pos, allow_unstable_dt=True)
    ens.set_velocities(np.tile([0.0, 0.0, -speed], (phases, 1, 1)))
    ens.run_prescribed(np.zeros((6 + int(3 * contact.shortest_contact_time(speed) / dt), 6)))
    return float(np.abs(ens.velocities()[:, 0, 2] / speed / 0.7 - 1).max())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--cells", type=int, default=8)
    ap.add_argument("--out", default="tests/bench/out")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for tangential in ("mindlin", "coulomb"):
        for dt in DTS:
            row = dict(contact=tangential, dt_us=dt * 1e6, restitution_error=restitution_error(dt, tangential))
            t0 = time.process_time()
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    ds = cell_response(1.0, 160, 5.0, duration_s=args.duration, cells=args.cells, contact=tangential,
                                       dt=dt, allow_unstable_dt=True)
                row.update(power_uw=float(ds.power_w) * 1e6, ci_uw=[float(v) * 1e6 for v in ds.power_ci_w.values],
                           balance=float(ds.energy_balance_error), warnings=sorted({str(w.message)[:60] for w in caught}))
            except FloatingPointError as exc:
                row.update(power_uw=None, ci_uw=None, balance=None, warnings=[str(exc)])
            row["cpu_s_per_cell_s"] = (time.process_time() - t0) / (args.cells * args.duration)
            rows.append(row)
            print(json.dumps(row), flush=True)
    ref = next(r for r in rows if r["contact"] == "mindlin" and r["dt_us"] == 0.25)["power_uw"]
    for r in rows:
        r["error_vs_ref"] = None if r["power_uw"] is None else r["power_uw"] / ref - 1
        r["error_vs_liggghts"] = None if r["power_uw"] is None else r["power_uw"] / LIGGGHTS_UW - 1
    (out / "bench_dem_tradeoff.json").write_text(json.dumps(rows, indent=1))

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for tangential, marker in (("mindlin", "o"), ("coulomb", "s")):
        sel = [r for r in rows if r["contact"] == tangential and r["power_uw"] is not None]
        cost = [r["cpu_s_per_cell_s"] for r in sel]
        err = [100 * abs(r["error_vs_ref"]) for r in sel]
        half = [100 * (r["ci_uw"][1] - r["ci_uw"][0]) / 2 / ref for r in sel]
        ax1.errorbar(cost, err, yerr=half, marker=marker, ls="-", capsize=3, label=tangential)
        for r, c, e in zip(sel, cost, err):
            ax1.annotate(f"{r['dt_us']:g} us", (c, e), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax2.loglog([r["dt_us"] for r in rows if r["contact"] == tangential],
                   [100 * r["restitution_error"] for r in rows if r["contact"] == tangential], marker=marker,
                   label=tangential)
    ax1.set_xscale("log")
    ax1.set_xlabel("cost (CPU s per simulated cell-second)")
    ax1.set_ylabel("|power - reference| (%)  [ref: mindlin 0.25 us]")
    ax1.set_title("5 g, 160 Hz, 36 spheres: power error vs cost")
    ax1.legend()
    ax2.set_xlabel("time step (us)")
    ax2.set_ylabel("worst restitution error (%), wall, 0.1 m/s")
    ax2.axhline(1.5, color="grey", ls=":")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(out / "dem_tradeoff.png", dpi=120)

    lines = ["| contact | dt (us) | power (uW) | 95% CI | vs ref | vs LIGGGHTS | restitution err | cost (CPU s/cell-s) | notes |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = "failed" if r["power_uw"] is None else f"{r['power_uw']:.1f}"
        ci = "-" if r["ci_uw"] is None else f"{r['ci_uw'][0]:.1f}-{r['ci_uw'][1]:.1f}"
        e1 = "-" if r["error_vs_ref"] is None else f"{100 * r['error_vs_ref']:+.1f}%"
        e2 = "-" if r["error_vs_liggghts"] is None else f"{100 * r['error_vs_liggghts']:+.1f}%"
        lines.append(f"| {r['contact']} | {r['dt_us']:g} | {p} | {ci} | {e1} | {e2} | {100 * r['restitution_error']:.2f}% "
                     f"| {r['cpu_s_per_cell_s']:.2f} | {'; '.join(r['warnings'])} |")
    (out / "bench_dem_tradeoff.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
