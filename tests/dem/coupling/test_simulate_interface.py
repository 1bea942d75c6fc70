"""One simulator interface: ``simulate(scene, fidelity=...)`` returns the same variables at L0, L1, L2."""

import copy
import json
import warnings

import numpy as np
import pytest

from hcdamp.data.datasets.simulation import check_simulation, recording_of
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.lumped import simulate_l0
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.dem.coupling.simulate import L2_NOT_IDENTIFIED, excited_modes, simulate
from hcdamp.dem.coupling.transient import simulate_l2

BASE = {
    "plate": {"mesh": "14x13"},
    "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 4}],
    "excitation": {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": 100.0, "f1_hz": 300.0, "duration_s": 1.0},
}
VARIABLES = {"frf", "mode_frequency", "mode_damping_ratio", "mode_reason"}


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="no retained mode has label")
        yield


def _bare_short():
    d = copy.deepcopy(BASE)
    d["patch"][0]["fill"] = 0
    d["excitation"].update(f0_hz=120.0, f1_hz=160.0, duration_s=0.05)
    return scene_from_dict(d)


def test_l0_through_simulate_is_simulate_l0():
    s = scene_from_dict(BASE)
    r = simulate(s, "L0")
    model, frf = simulate_l0(s)
    ref = excited_modes(model, list(s.excited_damping))
    np.testing.assert_array_equal(r.mode_frequency.values, [m["frequency_hz"] for m in ref])
    np.testing.assert_array_equal(r.frf.values, frf.frf.values[:, :, 0])
    assert r.attrs["fidelity"] == "L0" and r.attrs["requested_fidelity"] == "L0" and r.attrs["plan_reason"] == "requested"


def test_same_variables_at_every_fidelity_and_auto_records_its_reason():
    s = scene_from_dict(BASE)
    results = {fid: simulate(s, fid) for fid in ("L0", "L1", "auto")}
    results["L2"] = simulate(_bare_short(), "L2", progress=False)
    for fid, r in results.items():
        assert VARIABLES <= set(r.data_vars), fid
        assert r.frf.dims == ("frequency", "response") and r.sizes["response"] == 13 and r.sizes["frequency"] > 0
        check_simulation(r, fid)
    auto = results["auto"]
    assert auto.attrs["requested_fidelity"] == "auto" and auto.attrs["fidelity"] == "L1"
    assert json.loads(auto.attrs["plan"])["reason"] == auto.attrs["plan_reason"] != "requested"
    # L1 at auto (one harmonic planned) is the requested L1, exactly
    np.testing.assert_array_equal(auto.mode_damping_ratio.values, results["L1"].mode_damping_ratio.values)
    # the particles damp (1,1) far above its bare 2.27 % at L1, not at L0 (rigid mass)
    k = list(results["L1"].label.values).index("(1,1)")
    assert results["L0"].mode_damping_ratio.values[k] == pytest.approx(0.0227)
    assert results["L1"].mode_damping_ratio.values[k] > 0.05


def test_l2_carries_its_recording_and_says_why_it_has_no_modes():
    s = _bare_short()
    r = simulate(s, "L2", progress=False)
    assert "accel" in r and r.attrs["fidelity"] == "L2"
    assert np.isnan(r.mode_damping_ratio.values).all() and set(r.mode_reason.values) == {L2_NOT_IDENTIFIED}
    rec = recording_of(r)
    direct = simulate_l2(s, progress=False)
    np.testing.assert_array_equal(rec.accel.values, direct.accel.values)  # the same run (deterministic)
    assert rec.attrs["fs"] == direct.attrs["fs"] and rec.attrs["schema"] == "recording"


def test_check_simulation_rejects_incomplete_results():
    r = simulate(scene_from_dict(BASE), "L0")
    bad = r.copy()
    bad["mode_damping_ratio"] = ("mode", np.full(r.sizes["mode"], np.nan))
    with pytest.raises(InputError, match="no damping ratio and no reason"):
        check_simulation(bad, "x.nc")
    with pytest.raises(InputError, match="x.nc: lacks the variable frf"):
        check_simulation(r.drop_vars("frf"), "x.nc")
    with pytest.raises(InputError, match="this L0 simulation result holds no recording"):
        recording_of(r)
    with pytest.raises(InputError, match="L2 only"):
        simulate(scene_from_dict(BASE), "L0", checkpoint="x.npz")
