"""The report's scene model at fidelity 'auto': the plan's L0/L1, its reason kept for the report."""

import warnings

import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.validation.pipeline import model_from_scene


def _scene(amplitude_g, kind="linear-sweep"):
    return scene_from_dict({"plate": {"mesh": "14x13"}, "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75}],
                            "excitation": {"kind": kind, "amplitude_g": amplitude_g, "f0_hz": 100.0,
                                           "f1_hz": 300.0, "duration_s": 1.0}})


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 14x13 to 600 Hz: not every Table 3 label is retained
        yield


def test_auto_model_below_lift_off_is_l0_with_its_reason():
    side = model_from_scene(_scene(0.01), "auto")
    assert side.frf.attrs["label"] == "L0" and "below lift-off" in side.frf.attrs["plan_reason"]
    plain = model_from_scene(_scene(0.01), "L0")
    assert "plan_reason" not in plain.frf.attrs
    assert (side.modes.frequency.values == plain.modes.frequency.values).all()


def test_auto_model_refuses_l2_with_the_plan_reason():
    with pytest.raises(InputError, match="fidelity auto needs L2: .*random"):
        model_from_scene(_scene(0.5, kind="random"), "auto")
