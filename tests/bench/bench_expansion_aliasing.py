"""Aliasing study: expansion with 7-11 sensors and eight modes, where the sensors cannot separate them all.

Run by hand from a clone (about 6 min of CPU for the full study):
  python tests/bench/bench_expansion_aliasing.py [--counts 7 9 11] [--random 3] [--truths A B] \
      [--write tests/expansion/data]

Runs :func:`hcdamp.validation.studies.expansion_aliasing.aliasing_study` (truths with core shear +30/-15 %,
densities +8 %, a soft patch; 5 % noise; layout families default subset, grid, cross, diagonal,
random) and prints per layout family and sensor count the misses (MAC < 0.9 unwarned) and false
alarms (warned, MAC >= 0.97) of auto, forced EMS and forced SEREP, the shared-basis SEREP of the
earlier automatic choice side by side, and the separations behind the aliasing thresholds.
With --write, stores aliasing_cases.csv and aliasing_bases.csv for tests/expansion/test_aliasing.py.
"""

import argparse
import pathlib

import numpy as np

from hcdamp.data.atomic import atomic_path
from hcdamp.expansion import diagnostics as dg
from hcdamp.validation.studies.expansion_aliasing import aliasing_study, derive_aliasing_thresholds, rates, study_layouts
from hcdamp.validation.studies.expansion_stability import MAC_BROKEN


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", type=int, nargs="+", default=[7, 9, 11])
    ap.add_argument("--random", type=int, default=3)
    ap.add_argument("--truths", nargs="+", default=["A", "B"])
    ap.add_argument("--write", default=None, help="folder for the CSV tables")
    a = ap.parse_args()
    cases, bases = aliasing_study(study_layouts(a.counts, a.random), truths=a.truths,
                                  progress=lambda s: print(s, flush=True))
    print(f"\n{cases.attrs['n_layouts']} layouts x truths {cases.attrs['truths']}: {cases.sizes['case']} cases, "
          f"{bases.sizes['basis']} SEREP bases; CPU {cases.attrs['cpu_s']:.0f} s")
    df = cases.to_dataframe()
    print("| family | sensors | cases | auto: broken / missed / false alarms | EMS: broken / missed / false alarms "
          "| SEREP: broken / missed / false alarms | earlier auto SEREP: broken where EMS warned |")
    print("|---|---|---|---|---|---|---|")
    for (fam, n), g in df.groupby(["family", "n_sensors"]):
        sub = cases.isel(case=g.index.values)
        cells = [f"{r['broken']} / {r['missed']} / {r['false_alarms']}" for r in (rates(sub, x) for x in ("auto", "ems", "serep"))]
        naive = int(((g.naive_mac < MAC_BROKEN) & g.ems_warned).sum())
        print(f"| {fam} | {n} | {len(g)} | " + " | ".join(cells) + f" | {naive} |")
    print("\nauto methods:", df.auto_method.value_counts().to_dict())
    worst = df.sort_values("auto_mac").head(8)
    print(worst[["truth", "layout", "target", "auto_method", "auto_mac", "auto_warned", "ems_mac", "alias_near",
                 "paired_ok", "ambiguous"]].to_string())
    d = derive_aliasing_thresholds(cases, bases)
    print("\nseparations:", {k: (round(v, 4) if isinstance(v, float) else v) for k, v in d.items()})
    print(f"code: MAX_SENSOR_AUTOMAC {dg.MAX_SENSOR_AUTOMAC}, MIN_PAIRED_MAC {dg.MIN_PAIRED_MAC}")
    if a.write:
        folder = pathlib.Path(a.write)
        folder.mkdir(parents=True, exist_ok=True)
        for name, table in (("aliasing_cases.csv", df), ("aliasing_bases.csv", bases.to_dataframe())):
            with atomic_path(folder / name) as tmp:
                table.to_csv(tmp, float_format="%.6g")
        print(f"wrote {folder}/aliasing_cases.csv, aliasing_bases.csv")


if __name__ == "__main__":
    main()
