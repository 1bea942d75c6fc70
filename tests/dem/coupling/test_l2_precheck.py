"""L2 runs are checked for what their identification needs before the transient is computed,
and a stepped sine is identified from its per-dwell FRF."""

import numpy as np
import pytest

import hcdamp.dem.coupling.transient as transient
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.excitation import dwell_schedule
from hcdamp.dem.coupling.scene import Excitation, G, scene_from_dict
from hcdamp.dem.coupling.virtual import virtual_recording
from hcdamp.validation.cli import main
from hcdamp.validation.simulate import l2_identification_problem, run_fidelity


def _scene_file(tmp_path, excitation):
    path = tmp_path / "scene.toml"
    path.write_text('[plate]\nmesh = "14x13"\n[excitation]\n' + "".join(f"{k} = {v}\n" for k, v in excitation.items()))
    return path


@pytest.fixture
def no_transient(monkeypatch):
    """Fail the test if the L2 transient is started."""
    def refuse(*args, **kwargs):
        raise AssertionError("the L2 transient was computed")

    monkeypatch.setattr(transient, "simulate_l2", refuse)


def _exit2_one_line(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hcdamp: error:") and "\n" not in err and "Traceback" not in err
    return err


def test_five_short_dwells_fail_before_the_transient(tmp_path, capsys, no_transient):
    """The issue's scene: five 0.15 s dwells; refused at once, naming the scene file and the numbers."""
    path = _scene_file(tmp_path, {"kind": '"stepped-sine"', "amplitude_g": 0.5,
                                  "frequencies_hz": "[140.0, 150.0, 160.0, 170.0, 180.0]", "dwell_s": 0.15})
    err = _exit2_one_line(["simulate", str(path), "--fidelity", "L2", "--no-progress"], capsys)
    assert f"{path}: stepped-sine excitation has 5 dwell frequencies" in err and "needs at least 20" in err
    assert err.endswith("nothing simulated")


def test_dwells_too_short_for_the_estimator(tmp_path, capsys, no_transient):
    freqs = ", ".join(f"{100.0 + 5 * k:g}" for k in range(24))
    path = _scene_file(tmp_path, {"kind": '"stepped-sine"', "frequencies_hz": f"[{freqs}]", "dwell_s": 0.1})
    err = _exit2_one_line(["simulate", str(path), "--fidelity", "L2"], capsys)
    assert "dwell at 100 Hz of 0.1 s leaves 5 whole cycles after the first 50% discarded" in err
    assert "needs 10 (a dwell of at least 0.2 s)" in err


def test_sweep_shorter_than_a_segment(tmp_path, capsys, no_transient):
    path = _scene_file(tmp_path, {"kind": '"random"', "f0_hz": 50.0, "f1_hz": 400.0, "duration_s": 1.5})
    err = _exit2_one_line(["simulate", str(path), "--fidelity", "L2"], capsys)
    assert "random excitation: recording of 1.5 s is shorter than one segment of 2 s needed for 0.5 Hz" in err


def test_with_an_output_the_recording_is_still_made(tmp_path, monkeypatch):
    """-o: the recording is the product: a warning up front, then the run."""
    scene = scene_from_dict({"plate": {"mesh": "14x13"}, "excitation": {
        "kind": "stepped-sine", "frequencies_hz": [150.0], "dwell_s": 0.2}})
    made = []
    monkeypatch.setattr(transient, "simulate_l2", lambda *a, **k: made.append(1) or _steady_recording(scene))
    with pytest.warns(RuntimeWarning, match="has 1 dwell frequencies.*the recording is written to"):
        with pytest.raises(InputError):  # then the identification refuses, as announced
            run_fidelity(scene, "L2", output=str(tmp_path / "rec.nc"), progress=False)
    assert made and (tmp_path / "rec.nc").exists()


def test_the_paper_sweep_passes():
    scene = scene_from_dict({"plate": {"mesh": "14x13"}})
    assert l2_identification_problem(scene, 0.5) is None


def _steady_recording(scene, modes_frf=None):
    """Steady-state sines per dwell at the sensors, from the L0 transmissibility of the same scene."""
    from hcdamp.dem.coupling.lumped import simulate_l0

    _, frf = simulate_l0(scene) if modes_frf is None else modes_frf
    exc = scene.excitation
    fs, amp = scene.fs, exc.amplitude_g * G
    n_per = int(round(exc.dwell_s * fs))
    base, resp = [], []
    phase = 0.0
    for f in exc.frequencies_hz:
        t = np.arange(n_per) / fs
        h = frf.frf.sel(reference="base", frequency=f).values  # (response,)
        e = np.exp(1j * (phase + 2 * np.pi * f * t))
        base.append(amp * e.imag)
        resp.append(np.imag(np.outer(h * amp, e)))
        phase += 2 * np.pi * f * exc.dwell_s
    sensors = scene.sensor_table()
    return virtual_recording(np.hstack(resp), np.concatenate(base), sensors, fs, exc)


def test_stepped_sine_identified_from_its_dwell_frf():
    """25 dwells across the first mode, steady state from the L0 model: the dwell path finds its ζ and f."""
    from hcdamp.dem.coupling.lumped import simulate_l0
    from hcdamp.validation.simulate import _identify_l2, excited_modes

    probe = scene_from_dict({"plate": {"mesh": "14x13"}, "patch": [], "modes": {"max_frequency_hz": 600.0},
                             "excitation": {"kind": "stepped-sine", "frequencies_hz": [100.0], "dwell_s": 0.2}})
    model, _ = simulate_l0(probe)
    first = excited_modes(model, list(probe.excited_damping))[0]
    fn, zeta = first["frequency_hz"], first["damping_ratio"]
    freqs = list(fn * (1 + 2 * zeta * np.linspace(-3, 3, 25)))
    scene = probe.with_excitation(frequencies_hz=tuple(freqs), duration_s=0.2 * len(freqs))
    assert l2_identification_problem(scene, 0.5) is None
    rec = _steady_recording(scene, simulate_l0(scene))
    assert list(rec.attrs["dwell_frequencies_hz"]) == pytest.approx(freqs)
    assert rec.attrs["dwell_starts_s"][1] == pytest.approx(0.2)
    found = _identify_l2(scene, rec, 0.5, "lscf")
    best = min(found, key=lambda m: abs(m["frequency_hz"] - fn))
    assert best["frequency_hz"] == pytest.approx(fn, rel=1e-3)
    assert best["damping_ratio"] == pytest.approx(zeta, rel=0.03)
    assert best["label"] == first["label"]


def test_virtual_recording_carries_the_schedule_of_a_stepped_sine_only():
    exc = Excitation(kind="stepped-sine", frequencies_hz=(100.0, 120.0), dwell_s=0.5, duration_s=1.0)
    sched = dwell_schedule(exc)
    assert list(sched["dwell_starts_s"]) == [0.0, 0.5] and list(sched["dwell_durations_s"]) == [0.5, 0.5]
    assert dwell_schedule(Excitation()) == {}
