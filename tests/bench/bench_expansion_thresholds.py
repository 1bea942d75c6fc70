"""Threshold study for the expansion diagnostics: when do EMS, static and SEREP go wrong?

Run by hand:
  python tests/bench/bench_expansion_thresholds.py [--mesh 56x52] [--random 8] \
      [--write tests/expansion/data]

Runs :func:`hcdamp.validation.studies.expansion_stability.threshold_study` (truth = built-in plate with
G_xz -15%, G_yz +10%, densities +5%; 13 sensors, 2% noise; 4 structured + N random
layouts) and prints the case table, the SEREP basis summary, the separations
(:func:`~hcdamp.validation.studies.expansion_stability.derive_thresholds`) and the code's thresholds.
With --write, stores the two tables as CSV (threshold_cases.csv, threshold_serep.csv) for
tests/expansion/test_thresholds.py.  The naive side-by-side is forced EMS vs auto.
"""

import argparse
import pathlib

import numpy as np

from hcdamp.data.atomic import atomic_path
from hcdamp.expansion import diagnostics as dg
from hcdamp.validation.studies.expansion_stability import derive_thresholds, study_layouts, threshold_study


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default="56x52")
    ap.add_argument("--random", type=int, default=8)
    ap.add_argument("--write", default=None, help="folder for the CSV tables")
    a = ap.parse_args()
    cases, bases = threshold_study(study_layouts(a.random), mesh=a.mesh, progress=lambda s: print(s, flush=True))
    df = cases.to_dataframe()
    print(f"\nmesh {a.mesh}; {cases.attrs['n_layouts']} layouts, {cases.sizes['case']} cases, "
          f"{bases.sizes['basis']} SEREP bases; CPU {cases.attrs['cpu_s']:.0f} s")
    print("| layout | mode | EMS MAC | noise gain | gap | EMS warned | auto method | auto MAC | static MAC | f / f_pinned,1 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for _, r in df.iterrows():
        print(f"| {r.layout} | {r.target} | {r.ems_mac:.4f} | {r.noise_gain:.3g} | {100 * r.gap:+.1f}% | "
              f"{'yes' if r.ems_warned else 'no'} | {r.auto_method} | {r.auto_mac:.4f} | {r.static_mac:.4f} | "
              f"{r.static_ratio:.2f} |")
    cond, bmin, nb = bases["condition"].values, bases["min_mac"].values, bases["n_basis"].values
    print("\nSEREP bases (4 target-nearest FE modes + random others): min MAC over the 4 modes by cond_2")
    print("| cond_2 range | bases (<= 6 modes) | min MAC | bases (7-12 modes) | min MAC |")
    print("|---|---|---|---|---|")
    for lo, hi in ((1, 5), (5, 10), (10, 20), (20, 50), (50, 100), (100, 1e3), (1e3, np.inf)):
        cells = []
        for sel_n in (nb <= 6, nb > 6):
            sel = sel_n & (cond >= lo) & (cond < hi)
            cells += [str(sel.sum()), f"{bmin[sel].min():.4f}" if sel.any() else "-"]
        print(f"| [{lo:g}, {hi:g}) | " + " | ".join(cells) + " |")
    d = derive_thresholds(cases, bases)
    print("\nseparations:", {k: (round(v, 4) if isinstance(v, float) else v) for k, v in d.items()})
    print(f"code: MIN_PINNED_GAP {dg.MIN_PINNED_GAP}, MAX_NOISE_GAIN {dg.MAX_NOISE_GAIN}, "
          f"MAX_STATIC_RATIO {dg.MAX_STATIC_RATIO}, MAX_SEREP_CONDITION {dg.MAX_SEREP_CONDITION}")
    if a.write:
        folder = pathlib.Path(a.write)
        folder.mkdir(parents=True, exist_ok=True)
        for name, table in (("threshold_cases.csv", df), ("threshold_serep.csv", _serep_table(bases))):
            with atomic_path(folder / name) as tmp:
                table.to_csv(tmp, float_format="%.6g")
        print(f"wrote {folder}/threshold_cases.csv, threshold_serep.csv")


def _serep_table(bases):
    t = bases[["layout", "n_basis", "condition", "min_mac"]].to_dataframe()
    for j, target in enumerate(bases["target"].values):
        t[f"mac{target}"] = bases["mac"].values[:, j]
    return t


if __name__ == "__main__":
    main()
