"""Why L1 damps more than Table 5: the variants of validation/studies/representation.py.

Run by hand (results in BENCHMARKS.md (representation), figures in tests/bench/out/)::

    python tests/bench/bench_representation.py [MINDLIN_MAP.h5]

1. Acting cells (representation / scaling) swept 0 -> 2400 at the six fills of Table 5,
   with the acting-cell counts that match each mode (exp and comp).
2. Contact model: shipped Coulomb map vs a Mindlin map at 75% (file given on the command
   line, default tests/bench/out/acrylic_mindlin_n27.h5, built here with the default grid
   ``surrogate.build_map(0.75, contact="mindlin")`` when missing).
3. Base amplitude 0.1-1 g at 75%, all cells and paper-literal cells.
4. Added mass: frequency drops, rigid vs L1.
1c/5. Frequency-independent maps; acting cells x base amplitude (a two-knob diagnostic).
Cost: the study's shared modal plate against the naive route (``harmonic.solve_scene``
per case, rebuilding the plate), median of 3.
"""

import os
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from hcdamp.dem.coupling.surrogate import PAPER_FILLS, build_map, load_map, read_map, write_map
from hcdamp.validation.studies import representation as R

OUT = Path(__file__).parent / "out"
ACTING = (0, 25, 50, 100, 175, 250, 350, 500, 700, 1000, 1400, 1800, 2400)


def cost_ratio(setup, m):
    from hcdamp.dem.coupling.harmonic import solve_scene

    ours, naive = [], []
    for _ in range(3):
        t = time.process_time()
        R.l1_modes(setup, m)
        ours.append(time.process_time() - t)
        t = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            solve_scene(setup.scene, maps=[m], frequency_hz=setup.frequency_hz)
        naive.append(time.process_time() - t)
    return statistics.median(ours), statistics.median(naive)


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    OUT.mkdir(exist_ok=True)
    t0 = time.perf_counter()
    setup = R.paper_setup()
    maps = [load_map(f) for f in PAPER_FILLS]
    lit = R.paper_literal_cells([0.05, 0.025])
    print(f"paper-literal acting cells (7 per node, 25-50 mm pitch): {lit[0]:.0f}-{lit[1]:.0f}")

    # 1. acting cells
    sw = R.acting_cells_sweep(setup, PAPER_FILLS, ACTING, maps)
    sw.to_netcdf(OUT / "representation_sweep.nc", engine="h5netcdf")
    print("\n## zeta vs acting cells (L1 hb)")
    for fi, fill in enumerate(sw.fill.values):
        print(f"\nfill {fill:g} (mass per cell {float(sw.acting_mass_kg[fi, -1]) / 2400 * 1e3:.4f} g)")
        print("| mode | " + " | ".join(f"{int(n)}" for n in sw.acting_cells.values) + " | exp | comp |")
        for k, lab in enumerate(sw.label.values):
            z = sw.damping_ratio.isel(fill=fi, mode=k).values
            print(f"| {lab} | " + " | ".join(f"{v:.4f}" for v in z)
                  + f" | {float(sw.exp[fi, k]):.4f} | {float(sw.comp[fi, k]):.4f} |")
        print("cell_g: " + "; ".join(f"{lab}: " + ",".join(f"{v:.1f}" for v in sw.cell_accel.isel(fill=fi, mode=k).values)
                                     for k, lab in enumerate(sw.label.values)))
        print("f_L1: " + "; ".join(f"{lab}: " + ",".join(f"{v:.1f}" for v in sw.frequency.isel(fill=fi, mode=k).values)
                                   for k, lab in enumerate(sw.label.values)))
        print("resolved all:", bool(sw.resolved.isel(fill=fi).all()))
    for target in ("exp", "comp"):
        mt = R.match_acting_cells(sw, target)
        print(f"\n## acting cells matching Table 5 {target}")
        print("| fill | " + " | ".join(mt.label.values) + " |")
        for fi, fill in enumerate(mt.fill.values):
            cells = []
            for k in range(mt.sizes["mode"]):
                st = mt.status.values[fi, k]
                cells.append(f"{mt.acting_cells.values[fi, k]:.0f} ({100 * mt.acting_fraction.values[fi, k]:.1f}%)"
                             if st == "match" else st)
            print(f"| {fill:g} | " + " | ".join(cells) + " |")
        ok = mt.acting_cells.values[np.isfinite(mt.acting_cells.values)]
        if ok.size:
            print(f"matched: {ok.size}, median {np.median(ok):.0f}, range {ok.min():.0f}-{ok.max():.0f}, "
                  f"max/min {ok.max() / ok.min():.1f}")
        mt.drop_vars("status").to_netcdf(OUT / f"representation_match_{target}.nc", engine="h5netcdf")

    ex = R.paper_error(sw.sel(fill=list(R.EXPERIMENT_FILLS)), "exp")
    print("\n## error vs experiment over the 12 modes of 50/75/86.1% (one acting count for all)")
    print("| acting cells | " + " | ".join(f"{int(n)}" for n in sw.acting_cells.values) + " |")
    print("| mean abs % | " + " | ".join(f"{100 * v:.0f}" for v in ex.mean_abs_error.values) + " |")
    print("| max abs % | " + " | ".join(f"{100 * v:.0f}" for v in ex.max_abs_error.values) + " |")
    best = int(np.argmin(ex.mean_abs_error.values))
    print(f"best on this grid: {sw.acting_cells.values[best]:.0f} cells, "
          f"errors % " + " ".join(f"{100 * v:+.0f}" for v in ex.error.isel(acting_cells=best).values.ravel()))

    # 1c. the same with frequency-independent maps (the bed without its own ~1 kHz contact dynamics)
    fi = R.acting_cells_sweep(setup, R.EXPERIMENT_FILLS, ACTING,
                              [R.frequency_independent_map(maps[list(PAPER_FILLS).index(f)]) for f in R.EXPERIMENT_FILLS])
    mfi = R.match_acting_cells(fi, "exp")
    print("\n## frequency-independent maps (125 Hz column): acting cells matching exp")
    print("| fill | " + " | ".join(mfi.label.values) + " |")
    for fi_, fill in enumerate(mfi.fill.values):
        print(f"| {fill:g} | " + " | ".join(f"{v:.0f}" if np.isfinite(v) else st for v, st in
                                          zip(mfi.acting_cells.values[fi_], mfi.status.values[fi_])) + " |")
    efi = R.paper_error(fi, "exp")
    print("mean/max abs % vs acting: " + " ".join(f"{int(n)}:{100 * a:.0f}/{100 * b:.0f}" for n, a, b in
                                                  zip(fi.acting_cells.values, efi.mean_abs_error.values,
                                                      efi.max_abs_error.values)))
    print("zeta at 2400, 75%: " + " ".join(f"{v:.4f}" for v in fi.damping_ratio.sel(fill=0.75).isel(acting_cells=-1).values))

    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True)
    colours = plt.cm.viridis(np.linspace(0, 0.9, sw.sizes["fill"]))
    for k, ax in enumerate(axes.ravel()):
        ax.axvspan(lit[0], lit[1], color="0.9", label="paper-literal (7 x 25-100 nodes)")
        for fi, fill in enumerate(sw.fill.values):
            ax.plot(sw.acting_cells[1:], sw.damping_ratio.isel(fill=fi, mode=k)[1:], "o-", ms=3, color=colours[fi],
                    label=f"L1 {100 * fill:.1f}%")
            ax.axhline(float(sw.comp[fi, k]), color=colours[fi], ls=":", lw=1)
            if np.isfinite(sw.exp[fi, k]):
                ax.axhline(float(sw.exp[fi, k]), color=colours[fi], ls="--", lw=1)
        ax.axhline(float(sw.bare_damping[k]), color="k", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"mode {sw.label.values[k]}  (dashed exp, dotted comp, black bare)")
        ax.set_ylabel("damping ratio")
    for ax in axes[1]:
        ax.set_xlabel("cells acting on the plate (of 2400)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "representation_acting_cells.png", dpi=110)

    # 2. contact model
    mind_path = Path(sys.argv[1]) if len(sys.argv) > 1 else OUT / "acrylic_mindlin_n27.h5"
    if not mind_path.exists():  # the default grid, like the shipped Coulomb maps (~35 CPU-s)
        write_map(build_map(0.75, "acrylic", "mindlin", progress=True), mind_path)
    mind = read_map(mind_path)
    cc = R.contact_comparison(setup, {"coulomb": maps[2], "mindlin": mind}, acting_cells=(None, 350.0))
    print(f"\n## contact model at 75% ({mind_path}, grid {mind.attrs['grid_accel_g']} g x "
          f"{mind.attrs['grid_frequency_hz']} Hz, map CPU {mind.attrs['cpu_s']:.0f} s)")
    print("| contact | acting | " + " | ".join(f"{lab} f / zeta / g" for lab in cc.label.values) + " |")
    for c in cc.contact.values:
        for n in cc.acting_cells.values:
            r = cc.sel(contact=c, acting_cells=n)
            print(f"| {c} | {n:.0f} | " + " | ".join(
                f"{float(r.frequency[k]):.1f} / {float(r.damping_ratio[k]):.4f} / {float(r.cell_accel[k]):.1f}"
                for k in range(cc.sizes["mode"])) + " |")
    for a in (1.0, 2.2, 3.0, 5.5, 11.0):
        for name, m in (("coulomb", maps[2]), ("mindlin", mind)):
            if a in m.accel.values:
                r = m.sel(accel=a, frequency=125.0)
                print(f"map {name} {a:g} g 125 Hz: mass_ratio {float(r.mass_ratio):.3f} "
                      f"kappa {float(r.damping_ratio):.3f}")

    # 3. amplitude
    am = R.amplitude_sweep(setup, (0.1, 0.25, 0.5, 1.0), 0.75, acting_cells=(None, 350.0), map_ds=maps[2])
    print("\n## zeta vs base amplitude at 75% (acting 2400 / 350)")
    print("| base g | " + " | ".join(f"{lab} zeta (cell g)" for lab in am.label.values) + " |")
    for n in am.acting_cells.values:
        for a in am.base_accel.values:
            r = am.sel(base_accel=a, acting_cells=n)
            print(f"| {a:g} [{n:.0f}] | " + " | ".join(f"{float(r.damping_ratio[k]):.4f} ({float(r.cell_accel[k]):.1f})"
                                                     for k in range(am.sizes["mode"])) + " |")
    print("exp: " + " ".join(f"{v:.4f}" for v in am.exp.values) + "  comp: " + " ".join(f"{v:.4f}" for v in am.comp.values))
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.6))
    for k, ax in enumerate(axes):
        for n, ls in zip(am.acting_cells.values, ("o-", "s--")):
            ax.plot(am.base_accel, am.damping_ratio.sel(acting_cells=n).isel(mode=k), ls, label=f"{n:.0f} cells")
        ax.axhline(float(am.exp[k]), color="r", ls="--", lw=1, label="exp")
        ax.axhline(float(am.comp[k]), color="m", ls=":", lw=1, label="comp")
        ax.set_xscale("log")
        ax.set_title(f"{am.label.values[k]}, 75%")
        ax.set_xlabel("base acceleration (g)")
    axes[0].set_ylabel("damping ratio")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "representation_amplitude.png", dpi=110)

    # 3b. combination: acting cells x base amplitude, 12 modes of 50/75/86.1%
    combo_n = (100.0, 175.0, 250.0, 350.0, 500.0, 700.0, 1000.0, 1400.0, 2400.0)
    combo_a = (0.1, 0.25, 0.5, 1.0)
    cs = [R.amplitude_sweep(setup, combo_a, f, acting_cells=combo_n, map_ds=maps[list(PAPER_FILLS).index(f)])
          for f in R.EXPERIMENT_FILLS]
    err = [R.paper_error(c, "exp", over=("mode",)) for c in cs]
    tot = sum(abs(e.error).sum("mode") for e in err) / 12
    mx = np.maximum.reduce([e.max_abs_error.values for e in err])
    print("\n## mean |error| % vs experiment (12 modes), base amplitude (rows) x acting cells (columns)")
    print("| base g | " + " | ".join(f"{n:.0f}" for n in combo_n) + " |")
    for i, a in enumerate(combo_a):
        print(f"| {a:g} | " + " | ".join(f"{100 * float(tot[i, j]):.0f} ({100 * mx[i, j]:.0f})"
                                        for j in range(len(combo_n))) + " |")
    i, j = np.unravel_index(int(np.argmin(tot.values)), tot.shape)
    print(f"closest: {combo_a[i]:g} g, {combo_n[j]:.0f} cells: mean {100 * float(tot[i, j]):.1f}%, max {100 * mx[i, j]:.0f}%;"
          " errors % " + " ".join(f"{100 * float(e.error[i, j, k]):+.0f}" for e in err for k in range(4)))

    fig, ax = plt.subplots(figsize=(7, 3.6))
    im = ax.imshow(100 * tot.values, origin="lower", aspect="auto", cmap="magma_r", vmax=60)
    ax.set_xticks(range(len(combo_n)), [f"{n:.0f}" for n in combo_n])
    ax.set_yticks(range(len(combo_a)), [f"{a:g}" for a in combo_a])
    for (r, c), v in np.ndenumerate(100 * tot.values):
        ax.text(c, r, f"{v:.0f}", ha="center", va="center", fontsize=8, color="w" if v > 35 else "k")
    ax.set_xlabel("cells acting on the plate (of 2400)")
    ax.set_ylabel("base acceleration (g)")
    ax.set_title("mean |error| % vs Table 5 exp, 12 modes (50/75/86.1%)")
    fig.colorbar(im, ax=ax)
    fig.tight_layout()
    fig.savefig(OUT / "representation_combination.png", dpi=110)

    # 4. added mass
    ad = R.added_mass(setup, PAPER_FILLS, maps)
    print("\n## added mass (all cells): f bare / L0 / L1 Hz, drop rigid / L1 %, effective share, bed m_eq/m, "
          "rigid share")
    for fi, fill in enumerate(ad.fill.values):
        r = ad.isel(fill=fi)
        print(f"| {fill:g} | " + " | ".join(
            f"{float(r.bare_frequency[k]):.1f}/{float(r.rigid_frequency[k]):.1f}/{float(r.frequency[k]):.1f} "
            f"{float(r.drop_rigid_percent[k]):.1f}/{float(r.drop_l1_percent[k]):.1f} "
            f"{float(r.effective_share[k]):.2f} {float(r.mass_ratio[k]):.2f} {float(r.rigid_share[k]):.2f}"
            for k in range(ad.sizes["mode"])) + " |")
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, lab in enumerate(ad.label.values):
        ax.plot(ad.fill, ad.drop_rigid_percent.isel(mode=k), "--", color=f"C{k}")
        ax.plot(ad.fill, ad.drop_l1_percent.isel(mode=k), "o-", color=f"C{k}", label=f"{lab} (dashed: rigid)")
    ax.set_xlabel("fill fraction")
    ax.set_ylabel("frequency drop vs bare model (%)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "representation_added_mass.png", dpi=110)

    # fixed-kappa reference: what a linear bed does with the acting mass (mu=0.3, kappa=0.6 like 75% at 2-3 g)
    cm = R.constant_map(0.75, 0.3, 0.6)
    zs = [R.l1_modes(setup, cm, n).damping_ratio.values for n in (175, 700, 2400)]
    print("\n## fixed kappa 0.6, mu 0.3 (linear bed), acting 175/700/2400: " +
          "; ".join(f"{lab}: " + "/".join(f"{z[k]:.4f}" for z in zs) for k, lab in enumerate(sw.label.values)))

    # what the cells would have to dissipate with all 2400 acting (linear bed, mu 0.3 like 75% at 2-3 g)
    for kap in (0.05, 0.1, 0.2):
        z = R.l1_modes(setup, R.constant_map(0.75, 0.3, kap)).damping_ratio.values
        print(f"fixed kappa {kap:g}, mu 0.3, 2400 cells at 75%: " + " ".join(f"{v:.4f}" for v in z))

    ours, naive = cost_ratio(setup, maps[2])
    print(f"\n## cost per case (CPU s, median of 3): shared setup {ours:.2f}, solve_scene per case {naive:.2f}, "
          f"ratio {naive / ours:.1f}x")
    print(f"\ntotal wall {time.perf_counter() - t0:.0f} s; nproc {os.cpu_count()}")


if __name__ == "__main__":
    main()
