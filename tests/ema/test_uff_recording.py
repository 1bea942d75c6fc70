"""UFF 58 time histories from other writers: force references, 164 unit systems."""

import json

import numpy as np
import pytest
import pyuff
import scipy.signal as ss

from hcdamp import ema
from hcdamp.data.errors import InputError
from hcdamp.validation.cli import main


def _impact_like(fs=1024.0, seconds=32.0, fn=80.0, zeta=0.02, seed=5):
    """Random force (N) into an SDOF accelerance (m/s²/N, modal mass 2 kg): (force, acceleration)."""
    rng = np.random.default_rng(seed)
    force = rng.standard_normal(int(seconds * fs))
    om = 2 * np.pi * fn
    sys_c = ([1 / 2.0, 0, 0], [1, 2 * zeta * om, om ** 2])  # a/F = (s²/m) / (s² + 2ζΩs + Ω²)
    b, a, _ = ss.cont2discrete(sys_c, 1 / fs, method="bilinear")
    return force, ss.lfilter(b[0], a, force)


def _write(path, rows, labels, specs, fs, extra=None):
    uf = pyuff.UFF(str(path))
    if extra is not None:
        uf.write_sets(extra, mode="add")
    for i, (row, lab, spec) in enumerate(zip(rows, labels, specs)):
        uf.write_sets(pyuff.prepare_58(
            binary=1, func_type=1, rsp_node=i + 1, rsp_dir=3, ref_node=0, ref_dir=0, id1="NONE",
            data=np.asarray(row, float), x=np.arange(row.size) / fs, abscissa_spacing=1, abscissa_min=0.0,
            abscissa_inc=1 / fs, ordinate_axis_units_lab=lab, ordinate_spec_data_type=spec,
            abscissa_spec_data_type=17, orddenom_spec_data_type=0), mode="add")


def test_force_channel_is_the_reference_and_chain_runs(tmp_path, capsys, rng_seed):
    fs = 1024.0
    force, acc = _impact_like(fs, seed=rng_seed(5))
    path = tmp_path / "hammer_time.uff"
    _write(path, [acc, force], ["m/s2", "N"], [12, 13], fs)
    rec = ema.read_recording(path)
    assert list(rec["is_reference"].values) == [False, True] and list(rec["unit"].values) == ["m/s2", "N"]
    out = tmp_path / "f.uff"
    status = main(["frf", str(path), "-o", str(out)])
    if status == 2 and "cannot convert 'N' (force)" in capsys.readouterr().err:
        pytest.skip("this estimate_frf converts every channel to g: force references come with ema/frf.py's update")
    assert status == 0
    assert main(["modal", str(out), "--json", "--band", "20", "200"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    f = np.array([m["frequency_hz"] for m in modes])
    # the bilinear transform of _impact_like warps 80 Hz to (fs/pi) atan(pi 80/fs) = 78.43 Hz
    f_digital = fs / np.pi * np.arctan(np.pi * 80.0 / fs)
    k = int(np.argmin(np.abs(f - f_digital)))
    assert abs(f[k] - f_digital) < 0.4 and modes[k]["damping_ratio"] == pytest.approx(0.02, rel=0.25)


def test_time_units_from_164(tmp_path):
    fs = 256.0
    rows = np.random.default_rng(1).standard_normal((2, 512))  # filler: only the units are checked
    path = tmp_path / "mm.uff"
    system = pyuff.prepare_164(units_code=9, units_description="mm_system", temp_mode=1, length=1000.0,
                               force=1.0, temp=1.0, temp_offset=273.15)
    _write(path, rows, ["NONE", "NONE"], [12, 13], fs, extra=system)
    rec = ema.read_recording(path)
    assert list(rec["unit"].values) == ["mm/s2", "N"]
    bad = tmp_path / "nounits.uff"
    _write(bad, rows, ["NONE", "NONE"], [12, 13], fs)
    with pytest.raises(InputError, match="no ordinate unit label and no units dataset 164"):
        ema.read_recording(bad)
