"""The recording schema: validation, units and the reference rule."""

import numpy as np
import pytest

from hcdamp import ema
from hcdamp.data.errors import InputError
from hcdamp.ema.recording import G, canonical_unit, unit_factor


def _rec(names=("1Z", "2Z", "base"), **kw):
    data = np.ones((len(names), 100), dtype=np.float32)
    return ema.make_recording(data, list(names), 1000.0, **kw)


def test_schema_fields(small_recording):
    rec = small_recording
    assert rec["accel"].dtype == np.float32 and rec["accel"].dims == ("channel", "time")
    assert rec.attrs["schema"] == "recording" and rec.attrs["fs"] == 2048.0
    assert list(rec["unit"].values) == ["g", "g", "m/s2"]
    assert list(rec["is_reference"].values) == [False, False, True]
    assert rec["time"].values[1] == pytest.approx(1 / 2048.0)
    ema.check_recording(rec)


def test_nan_and_inf_name_the_channel():
    data = np.zeros((3, 50))
    data[1, 10] = np.nan
    data[2, 3] = np.inf
    with pytest.raises(InputError, match=r"channel\(s\) 2Z, base"):
        ema.make_recording(data, ["1Z", "2Z", "base"], 100.0)


def test_non_uniform_time_base():
    t = np.arange(100) / 100.0
    t[60:] += 0.002  # one 20% longer step
    with pytest.raises(InputError, match="non-uniform time base"):
        ema.make_recording(np.zeros((1, 100)), ["1Z"], time=t)
    # jitter below the tolerance is accepted, fs from the median step
    t = np.arange(100) / 100.0 + 1e-7 * np.sin(np.arange(100))
    assert ema.make_recording(np.zeros((1, 100)), ["1Z"], time=t).attrs["fs"] == pytest.approx(100.0, rel=1e-5)


def test_mismatched_lengths_and_names():
    with pytest.raises(InputError, match=r"mismatched lengths \(1Z: 10, base: 9\)"):
        ema.make_recording([np.zeros(10), np.zeros(9)], ["1Z", "base"], 100.0)
    with pytest.raises(InputError, match="duplicate channel names 1Z"):
        ema.make_recording(np.zeros((2, 10)), ["1Z", "1Z"], 100.0)
    with pytest.raises(InputError, match="no sampling rate"):
        ema.make_recording(np.zeros((1, 10)), ["1Z"])


def test_unknown_unit():
    with pytest.raises(InputError, match="channel '2Z' has unknown unit 'mm'"):
        _rec(unit=["g", "mm", "g"])


def test_unit_spellings_and_conversion(small_recording):
    assert [canonical_unit(u) for u in ("G", "m/s^2", "m/s²", "M/S2")] == ["g", "m/s2", "m/s2", "m/s2"]
    assert unit_factor("g", "m/s2") == G == 9.80665
    si = ema.convert_units(small_recording, "m/s2")
    assert set(si["unit"].values) == {"m/s2"}
    np.testing.assert_allclose(si["accel"].values[0], small_recording["accel"].values[0] * G, rtol=1e-6)
    np.testing.assert_array_equal(si["accel"].values[2], small_recording["accel"].values[2])
    back = ema.convert_units(si, "g")
    np.testing.assert_allclose(back["accel"].values[:2], small_recording["accel"].values[:2], rtol=1e-6)
    np.testing.assert_allclose(back["accel"].values[2], small_recording["accel"].values[2] / G, rtol=1e-6)


def test_reference_rule():
    assert ema.select_reference(_rec(is_reference=[False, True, False])) == ["2Z"]  # flag first
    assert ema.select_reference(_rec()) == ["base"]  # then the name
    assert ema.select_reference(_rec(("1Z", "ref_shaker"))) == ["ref_shaker"]
    rec = _rec(node=[11, 12, 99])
    assert ema.select_reference(rec, "12") == ["2Z"]  # by node
    assert ema.select_reference(rec, "1Z") == ["1Z"]  # by name
    assert ema.select_reference(rec, ["1Z", 99]) == ["1Z", "base"]


def test_reference_errors_list_channels():
    with pytest.raises(InputError, match=r"no reference channel.*channels: 1Z, 2Z"):
        ema.select_reference(_rec(("1Z", "2Z")))
    with pytest.raises(InputError, match=r"'7Z' is not a channel name or node \(channels: 1Z, 2Z, base\)"):
        ema.select_reference(_rec(), "7Z")
    with pytest.raises(InputError, match="several channels could be the reference"):
        ema.select_reference(_rec(("1Z", "base", "ref2")))
    with pytest.raises(InputError, match="no response channel"):
        ema.select_reference(_rec(("1Z", "base")), ["1Z", "base"])
