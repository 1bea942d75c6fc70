"""L2 checkpoints: a run killed at any moment (SIGKILL, during a write too) and resumed in a
fresh process gives the uninterrupted run's recording, bit for bit; corrupt or foreign
checkpoints are refused.

Every run here is its own Python process, like a killed ``hcdamp simulate`` and its
``--resume``: a resumed process loads the kernels without the settling before them,
which is what made the recording depart (docs/notes/2026-12-19-checkpoint-resume.md).
The scene is small but takes every path of the paper's case: three dwells of a stepped
sine, a bed of 27 spheres per cell that impacts at 2 g, a dozen chunks, checkpoints
triggered by chunk count and by wall time.
"""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.checkpoint import load_checkpoint, save_checkpoint, stale_temporaries
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.dem.coupling.transient import run_fingerprint, simulate_l2

SCENE = {
    "plate": {"mesh": "14x13"},
    "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 8, "cells": 400}],
    "excitation": {"kind": "stepped-sine", "frequencies_hz": [150.0, 158.0, 166.0], "dwell_s": 0.02,
                   "amplitude_g": 2.0},
    "modes": {"max_frequency_hz": 600.0},
    "particles": {"settle_s": 0.002, "run_in_cycles": 2},
}

#: The run in its own process.  With a hold (argument 4, seconds > 0) every checkpoint write
#: sleeps inside ``np.savez`` (which :func:`~hcdamp.dem.coupling.checkpoint.save_checkpoint`
#: calls), after the state went into the temporary file and before its flush and rename: the
#: window in which a test kills the writer mid-write (patched here, in the driver process: the
#: package has no test hook).
DRIVER = """
import json, sys, time, warnings
import numpy as np
warnings.simplefilter("ignore")
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.dem.coupling.transient import run_fingerprint, simulate_l2
scene, out, kw, hold_s = json.loads(sys.argv[1]), sys.argv[2], json.loads(sys.argv[3]), float(sys.argv[4])
if hold_s > 0:
    savez = np.savez
    def held_savez(*args, **kwargs):
        savez(*args, **kwargs)
        time.sleep(hold_s)
    np.savez = held_savez  # only save_checkpoint calls np.savez in a run
rec = simulate_l2(scene_from_dict(scene), progress=False, **kw)
if rec is not None:
    np.save(out, rec.accel.values)
"""


def _start(tmp_path, name, hold_s=0.0, **kw):
    """A simulate_l2 run of SCENE in its own process; its recording goes to tmp_path/name.npy.

    `hold_s` (s) holds every checkpoint write that long inside the write (see :data:`DRIVER`).
    """
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    out = tmp_path / f"{name}.npy"
    return subprocess.Popen([sys.executable, str(script), json.dumps(SCENE), str(out), json.dumps(kw),
                             str(hold_s)], stderr=subprocess.PIPE, text=True), out


def _run(tmp_path, name, **kw):
    proc, out = _start(tmp_path, name, **kw)
    _, err = proc.communicate(timeout=1800)
    assert proc.returncode == 0, err
    return np.load(out)


def _wait_for(predicate, proc, timeout=900.0):
    t0 = time.monotonic()
    while not predicate():
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() - t0 < timeout
        time.sleep(0.005)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted recording (its own process, no checkpoint)."""
    return _run(tmp_path_factory.mktemp("ref"), "reference")


def _first_departure(a, b):
    bad = np.flatnonzero(np.any(a != b, axis=0))
    return f"first departure at sample {bad[0]} of {a.shape[1]}" if bad.size else "identical"


@pytest.mark.slow
@pytest.mark.long
def test_killed_during_a_checkpoint_write_resumes_to_the_identical_recording(tmp_path, reference):
    ckpt = tmp_path / "run.ckpt.npz"
    # every chunk checkpoints; each write is held 1 s after the state went into its temporary file
    proc, _ = _start(tmp_path, "killed", hold_s=1.0, checkpoint=str(ckpt),
                     checkpoint_every_chunks=1, checkpoint_every_s=1e9)
    _wait_for(ckpt.exists, proc)  # the first checkpoint is in place
    _wait_for(lambda: bool(stale_temporaries(ckpt)), proc)  # the second is being written
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert stale_temporaries(ckpt)  # the killed writer's temporary file ...
    done = int(load_checkpoint(ckpt, run_fingerprint(scene_from_dict(SCENE)))["chunk"])  # ... and the previous checkpoint, valid
    assert done >= 1
    resumed = _run(tmp_path, "resumed", checkpoint=str(ckpt), resume=True)
    assert np.array_equal(resumed, reference), _first_departure(resumed, reference)
    assert not ckpt.exists() and not stale_temporaries(ckpt)  # a completed run leaves nothing behind


@pytest.mark.slow
@pytest.mark.long
def test_killed_at_random_moments_resumes_to_the_identical_recording(tmp_path, reference, rng_seed):
    ckpt = tmp_path / "run.ckpt.npz"
    rng = np.random.default_rng(rng_seed(7))  # every draw of kill moments must resume to the identical recording
    # the wall-clock trigger (every chunk on any machine) and the chunk trigger every 3rd chunk.
    # The kill moments are drawn in chunks of progress (of the 12), not in seconds: a run that
    # finishes before a wall-clock kill would leave nothing to resume, on a fast or a slow machine.
    proc, _ = _start(tmp_path, "killed", checkpoint=str(ckpt), checkpoint_every_s=0.05,
                     checkpoint_every_chunks=3)
    _wait_for(lambda: _chunk(ckpt) >= int(rng.integers(1, 5)), proc)
    time.sleep(rng.uniform(0.0, 0.02))
    assert proc.poll() is None, "the run finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    first = int(np.load(ckpt)["chunk"])
    # the resumed run killed too, once it has checkpointed beyond where it started
    proc, _ = _start(tmp_path, "resumed", checkpoint=str(ckpt), resume=True, checkpoint_every_chunks=1)
    _wait_for(lambda: _chunk(ckpt) > first, proc)
    time.sleep(rng.uniform(0.0, 0.02))
    assert proc.poll() is None, "the resumed run finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    resumed = _run(tmp_path, "again", checkpoint=str(ckpt), resume=True)
    assert np.array_equal(resumed, reference), _first_departure(resumed, reference)


def _chunk(ckpt):
    """Chunks done in the checkpoint `ckpt` (0 if there is none yet)."""
    try:
        return int(np.load(ckpt)["chunk"])
    except FileNotFoundError:
        return 0


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 truncated zip", b"not a checkpoint at all"])
def test_a_corrupt_checkpoint_is_refused_with_one_line(tmp_path, content):
    ckpt = tmp_path / "run.ckpt.npz"
    ckpt.write_bytes(content)
    with pytest.raises(InputError, match="not a readable hcdamp checkpoint") as exc:
        load_checkpoint(ckpt, "0" * 64)
    assert len(str(exc.value).splitlines()) == 1


def test_a_truncated_checkpoint_is_refused_and_a_foreign_one_too(tmp_path):
    ckpt = tmp_path / "run.ckpt.npz"
    save_checkpoint(ckpt, "a" * 64, {"q": np.arange(100000.0)})
    assert np.array_equal(load_checkpoint(ckpt, "a" * 64)["q"], np.arange(100000.0))
    with pytest.raises(InputError, match="another scene"):
        load_checkpoint(ckpt, "b" * 64)
    data = ckpt.read_bytes()
    ckpt.write_bytes(data[: len(data) // 2])  # what a non-atomic writer killed mid-write would leave
    with pytest.raises(InputError, match="not a readable"):
        load_checkpoint(ckpt, "a" * 64)


def test_checkpoint_interval_must_be_positive(tmp_path):
    scene = scene_from_dict(SCENE)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InputError, match="checkpoint interval"):
            simulate_l2(scene, checkpoint=tmp_path / "x.npz", checkpoint_every_s=bad, progress=False)
    with pytest.raises(InputError, match="checkpoint_every_chunks"):
        simulate_l2(scene, checkpoint=tmp_path / "x.npz", checkpoint_every_chunks=0, progress=False)
