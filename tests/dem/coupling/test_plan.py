"""The plan: every ``auto`` choice of a scene resolved once, with its reason; ``fidelity="auto"``."""

import copy
import json
import warnings

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.plan import L0_LIFT_OFF_MARGIN, plan
from hcdamp.dem.coupling.scene import scene_from_dict

BASE = {
    "plate": {"mesh": "14x13"},
    "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 4}],
    "excitation": {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": 100.0, "f1_hz": 300.0, "duration_s": 1.0},
}


def _scene(**excitation):
    d = copy.deepcopy(BASE)
    d["excitation"].update(excitation)
    return scene_from_dict(d)


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="no retained mode has label")  # 14x13 to 600 Hz: no (3,3)
        yield


def test_bare_plate_is_l0():
    d = copy.deepcopy(BASE)
    d["patch"][0]["fill"] = 0
    p = plan(scene_from_dict(d))
    assert p.fidelity == "L0" and "bare plate" in p.reason and p.modes is None  # nothing solved for L0


def test_l0_below_lift_off_and_the_limit_is_where_it_says():
    """Gamma scales with the base amplitude (a linear model); auto is L0 just below the margin, not above."""
    low = plan(_scene(amplitude_g=0.01))
    assert low.fidelity == "L0" and "below lift-off" in low.reason
    gamma = low.checks["peak_cell_accel_g"]
    assert plan(_scene(amplitude_g=0.02)).checks["peak_cell_accel_g"] == pytest.approx(2 * gamma, rel=1e-9)
    # the resonance of (1,1) with the rigid bed amplifies the base ~Q = 1/(2 zeta) = 22 times (x mode shape)
    assert 10 < gamma / 0.01 < 40
    just_below = plan(_scene(amplitude_g=0.01 * 0.99 * L0_LIFT_OFF_MARGIN / gamma))
    just_above = plan(_scene(amplitude_g=0.01 * 1.01 * L0_LIFT_OFF_MARGIN / gamma))
    assert just_below.fidelity == "L0" and just_above.fidelity != "L0"


def test_l1_where_its_limits_hold():
    p = plan(_scene())
    assert p.fidelity == "L1" and p.harmonics == 1
    assert p.checks["second_harmonic"] == "none" and p.checks["tilt"] < 0.032
    assert p.checks["peak_cell_accel_g"] > 1  # the beds fly: L0 would not hold
    assert p.n_rep is None and p.n_modes == p.modes.sizes["mode"]


def test_l2_for_random_excitation_with_n_rep_resolved():
    p = plan(_scene(kind="random", f0_hz=100.0, f1_hz=300.0, duration_s=1.0, seed=1))
    assert p.fidelity == "L2" and "random" in p.reason
    assert p.n_rep == (4,) and p.n_rep_reason == "as given"


def test_l2_where_the_second_harmonic_matters_and_no_two_harmonic_map_exists():
    """64 % fill (23 particles) has a single-harmonic map but no two-harmonic one."""
    d = copy.deepcopy(BASE)
    d["patch"][0]["fill"] = 0.639
    d["excitation"].update(f0_hz=100.0, f1_hz=600.0)
    d["modes"] = {"max_frequency_hz": 1400.0}
    p = plan(scene_from_dict(d))
    assert p.fidelity == "L2", p.reason
    assert "no two-harmonic map" in p.reason and p.checks["second_harmonic"] != "none"


def test_requested_levels_and_bad_requests():
    s = _scene()
    p = plan(s, "L2")
    assert p.fidelity == "L2" and p.reason == "requested" and p.checks == {}
    assert json.loads(json.dumps(p.to_dict()))["fidelity"] == "L2"
    assert "fidelity L2 (requested)" in p.describe()
    with pytest.raises(InputError, match="fidelity must be one of"):
        plan(s, "L3")
    with pytest.raises(InputError, match="L1 only"):
        plan(s, "L0", harmonics=2)
    assert plan(s, "L1", harmonics=2).harmonics == 2


def test_plan_is_frozen_and_equal_for_equal_scenes():
    a, b = plan(_scene(), "L1"), plan(_scene(), "L1")
    assert a == b
    with pytest.raises(AttributeError):
        a.fidelity = "L2"
    assert np.array_equal(a.modes.frequency.values, b.modes.frequency.values)
