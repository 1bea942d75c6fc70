"""``hcdamp report``'s test file: a Universal File is FRFs when it holds 58 types 4/5, else a recording."""

import numpy as np

from hcdamp import ema
from hcdamp.validation.pipeline import load_test


def test_uff_frfs_and_uff_recordings(tmp_path):
    rng = np.random.default_rng(4)  # filler: the file kind and a bit-exact round trip are checked
    rec = ema.make_recording(rng.standard_normal((2, 8192)), ["1Z", "base"], 1024.0, is_reference=[False, True])
    time_file, frf_file = tmp_path / "rec.uff", tmp_path / "frf.unv"
    ema.write_recording_uff(rec, time_file)
    frf = ema.estimate_frf(rec, band=(5, 200))
    ema.write_frf_uff(frf, frf_file, binary=True)
    kind, data = load_test(time_file)
    assert kind == "recording" and list(data["channel"].values) == ["1Z", "base"]
    kind, data = load_test(frf_file)
    assert kind == "frf" and data.attrs["function"] == "transmissibility"
    np.testing.assert_array_equal(data["frf"].values, frf["frf"].values)
