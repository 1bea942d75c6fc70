"""L2 coupled transient: bare-plate exactness, static balance, rigid-bed limit, resumption."""

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.lumped import simulate_l0
from hcdamp.dem.coupling.modal import modal_plate, point_rows, sensor_rows
from hcdamp.dem.coupling.scene import G, scene_from_dict
from hcdamp.dem.coupling.transient import cell_layout, simulate_l2
from hcdamp.dem.particles.engine import CellEnsemble

MESH = {"mesh": "14x13"}


def _phasor(rec, channel, f, t_from):
    t = rec.time.values
    keep = t >= t_from
    x = rec.accel.sel(channel=channel).values[keep].astype(float)
    e = np.exp(-2j * np.pi * f * t[keep])
    return 2 * np.mean(x * e)


def _tiny(patches, excitation, settle=0.0, max_hz=600.0):
    return scene_from_dict({
        "plate": MESH, "patch": patches, "excitation": excitation, "modes": {"max_frequency_hz": max_hz},
        "particles": {"settle_s": settle},
    })


def test_bare_plate_steady_state_matches_analytic_transmissibility():
    f = 140.0
    exc = {"kind": "stepped-sine", "frequencies_hz": [f], "dwell_s": 0.4, "amplitude_g": 0.5}
    scene = _tiny([], exc)
    rec = simulate_l2(scene, progress=False)
    _, frf = simulate_l0(scene)  # a stepped sine: the FRF at its frequency, same modal plate
    H = frf.frf.sel(reference="base", frequency=f).values
    names = list(frf.response.values)
    for ch in ("1Z", "2Z", "6Z"):
        ratio = _phasor(rec, ch, f, 0.25) / _phasor(rec, "base", f, 0.25)
        assert ratio == pytest.approx(H[names.index(ch)], rel=5e-3)
    assert rec.attrs["particle_mass_kg"] == 0.0


def test_settled_bed_on_predeflected_plate_starts_at_rest():
    # 2 representative cells standing for 2400; base motion negligible: the plate must not ring
    patches = [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 2}]
    exc = {"kind": "stepped-sine", "frequencies_hz": [100.0], "dwell_s": 0.01, "amplitude_g": 1e-6}
    scene = _tiny(patches, exc)
    rec = simulate_l2(scene, progress=False)
    # the same weight released on an undeflected plate would start it ringing at
    # a(t=0) = Phi_s Omega^2 q_static at the centre
    plate, modes = modal_plate(scene)
    layout = cell_layout(scene)
    rows = point_rows(plate, modes, layout["x"], layout["y"])
    weight = -layout["particles"] * CellEnsemble(1, dt=scene.dt).contact.mass * G * layout["scale"]
    a_unbalanced = abs(sensor_rows(plate, modes, scene.sensor_table())[0] @ (rows[:, 0, :].T @ weight)) / G
    assert a_unbalanced > 0.1
    assert np.abs(rec.accel.sel(channel="1Z").values).max() < 0.1 * a_unbalanced
    assert rec.attrs["particle_mass_kg"] == pytest.approx(0.3203, rel=1e-3)
    assert rec.attrs["cells_per_representative"][0] == 1200.0


def test_resume_gives_the_identical_recording(tmp_path):
    patches = [{"centre_m": [0.0, 0.0], "fill": 0.139, "n_rep": 2, "cells": 50}]
    exc = {"kind": "stepped-sine", "frequencies_hz": [150.0], "dwell_s": 0.012, "amplitude_g": 2.0}
    scene = _tiny(patches, exc, settle=0.002)
    full = simulate_l2(scene, progress=False)
    ckpt = tmp_path / "run.ckpt.npz"
    assert simulate_l2(scene, checkpoint=ckpt, progress=False, stop_after_chunks=2) is None
    assert ckpt.exists()
    other = _tiny(patches, dict(exc, amplitude_g=1.0), settle=0.002)
    with pytest.raises(InputError, match="another scene"):
        simulate_l2(other, checkpoint=ckpt, resume=True, progress=False)
    killed_cpu = float(np.load(ckpt)["cpu_s"])
    assert killed_cpu > 0
    resumed = simulate_l2(scene, checkpoint=ckpt, resume=True, progress=False)
    assert np.array_equal(full.accel.values, resumed.accel.values)
    assert resumed.attrs["cpu_s"] > killed_cpu  # the whole run's CPU, the killed share included
    assert not ckpt.exists()


@pytest.mark.slow
def test_resting_bed_acts_as_rigid_mass():
    # below 1 g at the cells the bed rests on the floor: L2 -> L0 (rigidly attached mass)
    f = 100.0
    patches = [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 4}]
    exc = {"kind": "stepped-sine", "frequencies_hz": [f], "dwell_s": 0.2, "amplitude_g": 0.05}
    scene = _tiny(patches, exc, settle=0.01)
    rec = simulate_l2(scene, progress=False)
    _, frf = simulate_l0(scene)
    H = frf.frf.sel(reference="base", response="1Z", frequency=f).values
    ratio = _phasor(rec, "1Z", f, 0.1) / _phasor(rec, "base", f, 0.1)
    assert abs(ratio) < 1.0 / 0.05  # the cells stay below 1 g
    assert ratio == pytest.approx(H, rel=0.02)


def test_l2_memory_is_checked_before_the_run_allocates(monkeypatch):
    """A run sized beyond any machine is refused with the figure before its arrays exist, and the
    estimate tracks what a run really allocates: the growth of the traced peak between two durations
    is within a factor 2 of the growth of the estimate (measured 1.17 on a bare 14x13 plate)."""
    import tracemalloc

    import hcdamp.dem.coupling.transient as transient

    def started(*args, **kwargs):
        raise AssertionError("the run went past the memory check")

    exc = {"kind": "random", "f0_hz": 50.0, "f1_hz": 250.0, "duration_s": 1e9}  # ~7e3 TB of recording arrays
    with monkeypatch.context() as m:
        m.setattr(transient, "propagator", started)  # the first step after the check
        with pytest.raises(InputError, match=r"L2 run of 1e\+09 s \(.* time steps of 0 simulated cells\) needs "
                                             r"~[0-9.e+]+ TB of memory, .* available; reduce the problem size"):
            simulate_l2(_tiny([], exc), progress=False)

    estimates = []
    real = transient.check_memory
    monkeypatch.setattr(transient, "check_memory",
                        lambda need, what, available=None: estimates.append(need) or real(need, what, available))

    def scene(dwell_s):
        return _tiny([], {"kind": "stepped-sine", "frequencies_hz": [140.0], "dwell_s": dwell_s, "amplitude_g": 0.5})

    simulate_l2(scene(0.05), progress=False)  # the modal plate and the kernels, outside the measurement
    peaks = []
    for dwell_s in (0.5, 2.0):
        tracemalloc.start()
        simulate_l2(scene(dwell_s), progress=False)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    ratio = (peaks[1] - peaks[0]) / (estimates[-1] - estimates[-2])
    assert 0.5 < ratio < 2.0, ratio
