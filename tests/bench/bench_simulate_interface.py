"""Before/after check of the simulator interface: L0/L1 modes on the paper's scene and a short L2 recording.

Writes one ``.npz`` of the results through the entry every version has (``validation.simulate.run_fidelity``)
so two trees can be compared (``compare``)::

    python tests/bench/bench_simulate_interface.py run out/after.npz
    python tests/bench/bench_simulate_interface.py compare out/before.npz out/after.npz
    python tests/bench/bench_simulate_interface.py plan      # fidelity="auto" on paper-scene variants, CPU
    python tests/bench/bench_simulate_interface.py l2modes out/l2_after.json   # run_fidelity L2 (EMA) -> JSON


L0 and L1: the paper's centre scene (``data/scenes/paper_centre.toml``), its four excited modes.  L2: a
small scene (14x13 mesh, one 250 mm patch at 75 % fill with ``n_rep = "auto"``, 16 run-in cycles,
0.02 s of a 150-160 Hz sweep), the whole recording.
"""

import sys
import time
import warnings

import numpy as np

from hcdamp.dem.coupling.scene import load_scene, scene_from_dict
from hcdamp.validation.simulate import run_fidelity

L2_SCENE = {
    "plate": {"mesh": "14x13"},
    "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": "auto"}],
    "particles": {"target_accuracy": 0.2, "run_in_cycles": 16, "settle_s": 0.01},
    "excitation": {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": 150.0, "f1_hz": 160.0, "duration_s": 0.02},
}


def run(path):
    out, cpu = {}, {}
    scene = load_scene()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for fid in ("L0", "L1"):
            t0 = time.process_time()
            modes, data, _ = run_fidelity(scene, fid)
            cpu[fid] = time.process_time() - t0
            out[f"{fid}_frequency"] = np.array([m["frequency_hz"] for m in modes])
            out[f"{fid}_damping"] = np.array([m["damping_ratio"] for m in modes])
            out[f"{fid}_frf"] = data["frf"].values
        t0 = time.process_time()
        from hcdamp.dem.coupling.transient import simulate_l2

        rec = simulate_l2(scene_from_dict(L2_SCENE), progress=False)
        cpu["L2"] = time.process_time() - t0
    out["L2_accel"] = rec["accel"].values
    np.savez(path, **out)
    print(" ".join(f"{k} {v:.2f} CPU-s" for k, v in cpu.items()))


def compare(a, b):
    A, B = np.load(a), np.load(b)
    for k in sorted(A.files):
        x, y = A[k], B[k]
        if k.startswith("L2"):
            print(f"{k}: bit-identical {x.shape == y.shape and np.array_equal(x, y)}")
        else:
            rel = np.max(np.abs(x - y) / np.maximum(np.abs(x), 1e-300))
            print(f"{k}: max relative difference {rel:.3g}")


L2_IDENT_SCENE = {
    "plate": {"mesh": "14x13"},
    "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 1}],
    "particles": {"run_in_cycles": 0, "settle_s": 0.01},
    "excitation": {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": 100.0, "f1_hz": 200.0, "duration_s": 2.0},
}


def l2_modes(path):
    """run_fidelity at L2 with its EMA (modes and the run's representation, without the new 'plan' key) as JSON."""
    import json
    from pathlib import Path

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        modes, _, info = run_fidelity(scene_from_dict(L2_IDENT_SCENE), "L2", progress=False)
    info.pop("plan", None)
    Path(path).write_text(json.dumps({"modes": modes, "info": info}, sort_keys=True))


def plans():
    """What fidelity="auto" chooses on variants of the paper's scene, and the plan's CPU beside L1's."""
    from hcdamp.dem.coupling.plan import plan
    from hcdamp.dem.coupling.scene import read_scene_dict

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for label, amp, fill in (("0.01 g, 75 %", 0.01, 0.75), ("0.1 g, 75 %", 0.1, 0.75), ("0.5 g, 75 %", 0.5, 0.75),
                                 ("0.5 g, 63.9 %", 0.5, 0.639), ("0.5 g, bare", 0.5, 0.0)):
            d = read_scene_dict()
            d["excitation"] = dict(d["excitation"], amplitude_g=amp)
            d["patch"][0]["fill"] = fill
            scene = scene_from_dict(d)
            t0 = time.process_time()
            p = plan(scene, "auto")
            cpu = time.process_time() - t0
            print(f"{label}: {p.fidelity} (harmonics {p.harmonics}), plan {cpu:.2f} CPU-s: {p.reason}")
        t0 = time.process_time()
        run_fidelity(load_scene(), "L1")
        print(f"L1 of the paper's scene for comparison: {time.process_time() - t0:.2f} CPU-s")


if __name__ == "__main__":
    if sys.argv[1] == "plan":
        plans()
    elif sys.argv[1] == "l2modes":
        l2_modes(sys.argv[2])
    elif sys.argv[1] == "run":
        run(sys.argv[2])
    else:
        compare(sys.argv[2], sys.argv[3])
