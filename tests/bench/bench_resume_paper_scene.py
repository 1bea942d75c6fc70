"""A killed L2 run of the paper's centre scene resumes to the identical recording.

The case of the resume defect as it was found: the paper's centre scene
(`data/scenes/paper_centre.toml`) with ``n_rep`` 8 and a three-dwell stepped sine
(150/158/166 Hz, 0.2 s each, 0.5 g), checkpoints every 3 s of wall time.  Three processes:
an uninterrupted run; a run killed with SIGKILL a few seconds after its first checkpoint;
its resume.  Prints whether the two recordings are identical (``numpy.array_equal``) and,
if not, the first sample where they depart.  A few minutes on 2 cores.

Usage::

    python tests/bench/bench_resume_paper_scene.py [--after-checkpoint-s 4.3] [--folder DIR]
"""

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "data" / "scenes" / "paper_centre.toml"

DRIVER = """
import json, sys, tomllib, warnings
import numpy as np
warnings.simplefilter("ignore")
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.dem.coupling.transient import simulate_l2
d = tomllib.load(open(sys.argv[1], "rb"))
d["patch"][0]["n_rep"] = 8
d["excitation"] = {"kind": "stepped-sine", "amplitude_g": 0.5, "frequencies_hz": [150.0, 158.0, 166.0],
                   "dwell_s": 0.2}
rec = simulate_l2(scene_from_dict(d), progress=False, **json.loads(sys.argv[3]))
np.save(sys.argv[2], rec.accel.values)
"""


def _start(folder, name, **kw):
    script = folder / "driver.py"
    script.write_text(DRIVER)
    out = folder / f"{name}.npy"
    return subprocess.Popen([sys.executable, str(script), str(SCENE), str(out), json.dumps(kw)], cwd=ROOT), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--after-checkpoint-s", type=float, default=4.3, help="kill this long after the first checkpoint")
    ap.add_argument("--folder", default=None, help="scratch folder (default: a temporary one)")
    args = ap.parse_args(argv)
    folder = Path(args.folder or tempfile.mkdtemp(prefix="resume_"))
    folder.mkdir(parents=True, exist_ok=True)
    ckpt = folder / "run.ckpt.npz"
    ckpt.unlink(missing_ok=True)
    t0 = time.monotonic()
    proc, ref = _start(folder, "reference")
    assert proc.wait() == 0
    print(f"uninterrupted run: {time.monotonic() - t0:.0f} s wall")
    t0 = time.monotonic()
    proc, _ = _start(folder, "killed", checkpoint=str(ckpt), checkpoint_every_s=3.0)
    while not ckpt.exists():
        assert proc.poll() is None, "the run ended before its first checkpoint"
        time.sleep(0.05)
    time.sleep(args.after_checkpoint_s)
    assert proc.poll() is None, "the run ended before the kill: give a smaller --after-checkpoint-s"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    print(f"killed at {time.monotonic() - t0:.1f} s, checkpoint at chunk {int(np.load(ckpt)['chunk'])}")
    proc, res = _start(folder, "resumed", checkpoint=str(ckpt), checkpoint_every_s=3.0, resume=True)
    assert proc.wait() == 0
    a, b = np.load(ref), np.load(res)
    same = a.shape == b.shape and np.array_equal(a, b)
    print(f"recordings {a.shape}: identical = {same}")
    if not same and a.shape == b.shape:
        bad = np.nonzero((a != b).any(axis=0))[0]
        print(f"first departure at sample {bad[0]} of {a.shape[1]}, max difference {np.abs(a - b).max():.3g}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
