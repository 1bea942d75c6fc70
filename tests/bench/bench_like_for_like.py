"""Like-for-like Table 5: the a-priori L1 model per estimator beside the paper's experiment.

Runs ``hcdamp simulate --fidelity L1 --fill F --json`` (the paper's centre-patch scene, 0.5 g
sweep, 0.5 Hz lines) at the experiment's fills 50 / 75 / 86.1 % and prints, per fill and
mode, Table 5's experimental damping, the model's damping by estimator (half-power, circle,
LSCF through the one identification protocol of ``hcdamp.ema.protocol``, and the
linearised eigenvalue), the identification spread, the peak transmissibility at the
strongest sensor (loaded and bare) and the peak-equivalent damping there; then the mean /
worst |error| against the experiment per estimator.  About 30 s of CPU.

Run:  python tests/bench/bench_like_for_like.py [OUT.json]
"""

import contextlib
import io
import json
import sys

import numpy as np

from hcdamp.data import load_damping_table
from hcdamp.validation.cli import main as cli

FILLS = (0.5, 0.75, 0.861)
COLUMNS = ("half-power", "circle", "lscf", "linearised", "peak-equivalent")


def run(fill):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli(["simulate", "--fidelity", "L1", "--fill", f"{fill:g}", "--json"]) == 0
    return json.loads(buf.getvalue())


def _f(v, scale=1.0, digits=4):
    return "-" if v is None or not np.isfinite(v) else f"{v * scale:.{digits}f}"


def main(out=None):
    t5 = load_damping_table()
    rows, errors = [], {c: [] for c in COLUMNS}
    print("| fill | mode | exp | half-power | circle | lscf | linearised | spread (rel.) | sensor | T | T bare "
          "| zeta_eq | cpu s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for fill in FILLS:
        res = run(fill)
        row5 = t5.sel(fill_fraction=fill, method="nearest")
        exp = dict(zip(row5["label"].values, row5["exp"].values))
        for m in res["modes"]:
            s = m["peak_sensor"]
            by = dict(m["damping_by_estimator"], **{"peak-equivalent": m["zeta_peak_equivalent"][s]})
            e = float(exp.get(m["label"], np.nan))
            for c in COLUMNS:
                if np.isfinite(e):
                    errors[c].append(abs(by[c] / e - 1) if by[c] is not None else np.nan)
            spread = m["identification_spread"]
            print(f"| {fill:g} | {m['label']} | {_f(e)} | " + " | ".join(_f(by[c]) for c in COLUMNS[:4])
                  + f" | {_f(spread)} ({_f(m['identification_spread_relative'], 100, 0)}%) | {s} | "
                  f"{_f(m['peak_transmissibility'][s], 1, 2)} | {_f(m['peak_transmissibility_bare'][s], 1, 2)} | "
                  f"{_f(by['peak-equivalent'])} | {res['cpu_s']:.1f} |")
            rows.append(dict(fill=fill, exp=e, **m))
    print()
    print("| estimator | mean abs error vs exp | worst | estimates |")
    print("|---|---|---|---|")
    for c, err in errors.items():
        a = np.asarray(err, float)
        ok = a[np.isfinite(a)]
        print(f"| {c} | {_f(ok.mean() if ok.size else np.nan, 100, 0)}% | {_f(ok.max() if ok.size else np.nan, 100, 0)}% "
              f"| {ok.size} of {a.size} |")
    if out:
        with open(out, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main(*sys.argv[1:])
