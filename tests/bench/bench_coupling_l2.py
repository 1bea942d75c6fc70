"""Acceptance runs of L2 through the EMA path (hcdamp simulate --fidelity L2), side by side.

Cases (each one `hcdamp simulate` process, run concurrently; JSON to OUT/<case>.json):

* bare: 0% fill, the paper's 0.5 g linear sweep 10-1000 Hz at 10 Hz/s (99 s), 0.5 Hz
  resolution -> Table 3 (frequencies within 5%, damping "exactly": the model's ratios);
* m1..m4: REDUCED L2 at 75% centre fill: N_rep representative cells (default 8, each
  standing for 300 cells), a narrow 0.5 g linear sweep around each excited mode, 2 Hz
  resolution -> compared with Table 5 (never fitted);
* two75, two861: two patches, centre and (L/3, 0), at 75% and 86.1%, the mode-1 band.

Run:  python tests/bench/bench_coupling_l2.py OUT [N_REP]
Then: python tests/bench/bench_coupling_l2.py OUT --table
      python tests/bench/bench_coupling_l2.py OUT --reanalyse NAME FMIN FMAX
(the last re-runs the EMA on a written recording with LSCF, half-power and circle fit: the
recording is written before the identification, which may refuse a heavily damped band).
"""

import json
from pathlib import Path
import subprocess
import sys

HCDAMP = [sys.executable, "-m", "hcdamp.validation.cli"]  # the hcdamp of this interpreter's environment
L = 1.4


def cases(n_rep):
    sweep = "kind=linear-sweep,amplitude_g=0.5,f0_hz={},f1_hz={},duration_s={}"
    red = ["--fidelity", "L2", "--fill", "0.75", "--n-rep", str(n_rep), "--resolution", "2"]
    two = ["--patch=0,0", f"--patch={L / 3:.6f},0", "--n-rep", str(max(n_rep // 2, 1)), "--resolution", "2"]
    return {
        "bare": ["--fidelity", "L2", "--fill", "0"],
        "m1": red + ["--excitation", sweep.format(110, 170, 1.2)],
        "m2": red + ["--excitation", sweep.format(440, 540, 1.0)],
        "m3": red + ["--excitation", sweep.format(535, 620, 0.85)],
        "m4": red + ["--excitation", sweep.format(800, 920, 0.8)],
        "two75": ["--fidelity", "L2", "--fill", "0.75"] + two + ["--excitation", sweep.format(110, 170, 1.8)],
        "two861": ["--fidelity", "L2", "--fill", "0.861"] + two + ["--excitation", sweep.format(110, 170, 1.8)],
    }


def run(out, n_rep):
    out.mkdir(parents=True, exist_ok=True)
    procs = {}
    for name, argv in cases(n_rep).items():
        if (out / f"{name}.json").exists():
            continue
        cmd = [*HCDAMP, "simulate", *argv, "--json", "--no-progress", "-o", str(out / f"{name}.nc")]
        if (out / f"{name}.nc.ckpt.npz").exists():
            cmd.append("--resume")  # a killed run continues from its checkpoint
        (out / f"{name}.cmd").write_text(" ".join(cmd) + "\n")
        procs[name] = subprocess.Popen(cmd, stdout=open(out / f"{name}.json.tmp", "w"),
                                       stderr=open(out / f"{name}.err", "w"))
    for name, p in procs.items():
        p.wait()
        if p.returncode == 0:
            (out / f"{name}.json.tmp").rename(out / f"{name}.json")
        print(name, "exit", p.returncode, flush=True)


def table(out):
    from hcdamp.data import load_bare_modes, load_damping_table

    t3 = load_bare_modes()
    t5 = load_damping_table()
    res = {p.stem: json.loads(p.read_text()) for p in out.glob("*.json")}
    if "bare" in res:
        print("bare plate (L2 virtual recording -> H1 -> LSCF) vs Table 3")
        print("| mode | Table 3 f (Hz) | L2 f (Hz) | diff | model zeta | EMA zeta | diff |")
        print("|---|---|---|---|---|---|---|")
        got = {m.get("label"): m for m in res["bare"]["modes"]}
        for lab, f, z in zip(t3.label.values, t3.frequency.values, t3.damping_ratio.values):
            if lab in got:
                g = got[lab]
                print(f"| {lab} | {f:.1f} | {g['frequency_hz']:.1f} | {g['frequency_hz'] / f - 1:+.1%} | {z:.4f} | "
                      f"{g['damping_ratio']:.4f} | {g['damping_ratio'] / z - 1:+.1%} |")
        print(f"cpu_s {res['bare']['cpu_s']:.0f}")
    row = t5.sel(fill_fraction=0.75)
    print("\nreduced L2, centre patch 75% vs Table 5 (exp, comp)")
    print("| mode | L2 f (Hz) | L2 zeta | exp | comp | L2/exp | cells per rep | particle mass (kg) | cpu_s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for k, name in enumerate(("m1", "m2", "m3", "m4")):
        if name not in res:
            continue
        lab = str(t5.label.values[k])
        ms = [m for m in res[name]["modes"] if m.get("label") == lab]
        if not ms:
            print(f"| {lab} | not identified: {res[name]['modes']} |")
            continue
        m = ms[0]
        e, c = float(row.exp.values[k]), float(row.comp.values[k])
        print(f"| {lab} | {m['frequency_hz']:.1f} | {m['damping_ratio']:.4f} | {e:.4f} | {c:.4f} | "
              f"{m['damping_ratio'] / e:.2f} | {res[name]['cells_per_representative'][0]:.0f} | "
              f"{res[name]['particle_mass_kg']:.3f} | {res[name]['cpu_s']:.0f} |")
    for name in ("two75", "two861"):
        if name in res:
            print(f"\n{name}: " + json.dumps(res[name]))


def reanalyse(out, name, fmin, fmax, resolution=2.0):
    import warnings

    import numpy as np
    import xarray as xr

    from hcdamp.ema.frf import estimate_frf
    from hcdamp.ema.modal import identify

    warnings.simplefilter("ignore")
    rec = xr.load_dataset(out / f"{name}.nc", engine="h5netcdf")
    frf = estimate_frf(rec, reference="base", resolution=resolution, band=(fmin, fmax))
    h = np.abs(frf.frf.sel(response="1Z").values.ravel())
    k = int(h.argmax())
    coh = float(frf.coherence.sel(response="1Z").values.ravel()[k])
    print(f"{name}: |H| peak at 1Z {h[k]:.2f} g/g at {frf.frequency.values[k]:.1f} Hz, coherence {coh:.3f}")
    for method in ("lscf", "half-power", "circle"):
        try:
            r = identify(frf, method=method)
            print(f"  {method}: " + ", ".join(f"{f:.1f} Hz zeta {z:.4f}" for f, z in
                                             zip(r.frequency.values, r.damping_ratio.values)))
        except Exception as exc:  # report every method's refusal
            print(f"  {method}: refused ({exc})")


if __name__ == "__main__":
    out = Path(sys.argv[1])
    if "--reanalyse" in sys.argv:
        i = sys.argv.index("--reanalyse")
        reanalyse(out, sys.argv[i + 1], float(sys.argv[i + 2]), float(sys.argv[i + 3]))
    elif "--table" in sys.argv:
        table(out)
    else:
        run(out, int(sys.argv[2]) if len(sys.argv) > 2 else 8)
