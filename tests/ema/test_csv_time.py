"""CSV time columns: the spacing tolerance follows the printed precision of the column."""

import numpy as np
import pytest

from hcdamp import ema
from hcdamp.data.errors import InputError


def _write(path, times, n_ch=2, fmt="{:.6f}"):
    rows = np.random.default_rng(3).standard_normal((times.size, n_ch))  # filler: only the time column is checked
    lines = ["time [s],1Z [g],base [g]"]
    lines += [fmt.format(t) + "," + ",".join(f"{v:.5g}" for v in r) for t, r in zip(times, rows)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("fs", [3200.0, 12800.0, 25600.0])
def test_six_decimal_times_are_uniform(tmp_path, fs):
    """Times printed with 6 decimals (±0.5 µs rounding) read as uniform, and fs is exact."""
    n = 20000
    path = _write(tmp_path / "rec.csv", np.arange(n) / fs)
    rec = ema.read_recording_csv(path)
    # fs from the whole column: rounding error 1 µs over (n-1) steps
    assert rec.attrs["fs"] == pytest.approx(fs, rel=2e-6 * fs / (n - 1) + 1e-12)


@pytest.mark.parametrize("fs", [3200.0, 25600.0])
def test_six_decimal_times_still_catch_a_glitch(tmp_path, fs):
    """A sample 20% of a step off is non-uniform whatever the printed precision."""
    t = np.arange(4000) / fs
    t[2000:] += 0.2 / fs
    with pytest.raises(InputError, match="non-uniform time base"):
        ema.read_recording_csv(_write(tmp_path / "glitch.csv", t))


def test_exponent_times_use_their_own_precision(tmp_path):
    """'%.6e' times: the quantum is that of the largest printed value; uniform at 12.8 kHz."""
    fs = 12800.0
    path = _write(tmp_path / "e.csv", np.arange(1, 5000) / fs, fmt="{:.6e}")
    assert ema.read_recording_csv(path).attrs["fs"] == pytest.approx(fs, rel=1e-5)


def test_too_coarse_times_are_refused(tmp_path):
    """Times printed to 0.1 ms at 25.6 kHz cannot tell samples apart: one clear line."""
    path = _write(tmp_path / "coarse.csv", np.arange(2000) / 25600.0, fmt="{:.4f}")
    with pytest.raises(InputError, match=r"coarse.csv: time base is not finite and increasing \(sample 1 repeats"):
        ema.read_recording_csv(path)
