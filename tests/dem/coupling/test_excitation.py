"""Base excitation signals: frequency law, amplitude, band, onset."""

import numpy as np
import pytest

from hcdamp.dem.coupling.excitation import (band, band_lines, base_acceleration, dwell_table, instantaneous_frequency,
                                            onset_time, random_grid)
from hcdamp.dem.coupling.scene import G, Excitation


def _zero_crossing_frequency(a, t):
    s = np.flatnonzero(np.diff(np.signbit(a)))
    tc = t[s] - a[s] * (t[s + 1] - t[s]) / (a[s + 1] - a[s])
    return 0.5 * (tc[1:] + tc[:-1]), 0.5 / np.diff(tc)


@pytest.mark.parametrize("kind", ["linear-sweep", "log-sweep"])
def test_sweeps_follow_their_frequency_law(kind):
    exc = Excitation(kind=kind, amplitude_g=0.5, f0_hz=50.0, f1_hz=400.0, duration_s=2.0)
    t = np.arange(0, 2.0, 1 / 51200)
    a = base_acceleration(exc, t)
    tm, f = _zero_crossing_frequency(a, t)
    keep = tm > 0.2
    assert np.allclose(f[keep], instantaneous_frequency(exc, tm[keep]), rtol=2e-3)
    assert np.abs(a).max() == pytest.approx(0.5 * G, rel=1e-3)


def test_stepped_sine_is_phase_continuous_and_onset_is_smooth():
    exc = Excitation(kind="stepped-sine", amplitude_g=1.0, frequencies_hz=(100.0, 150.0), dwell_s=0.5, duration_s=1.0)
    t = np.arange(0, 1.0, 1e-5)
    a = base_acceleration(exc, t)
    assert np.abs(np.diff(a)).max() < 2 * np.pi * 150 * G * 1e-5 * 1.01  # no jumps
    assert onset_time(exc) == pytest.approx(0.03)
    assert np.abs(a[t < 0.003]).max() < 0.03 * G  # raised-cosine start


def test_random_is_band_limited_with_rms(rng_seed):
    exc = Excitation(kind="random", amplitude_g=0.3, f0_hz=100.0, f1_hz=500.0, duration_s=4.0, seed=rng_seed(3))
    grid = random_grid(exc, 12800.0)
    assert np.sqrt(np.mean(grid**2)) == pytest.approx(0.3 * G, rel=1e-9)
    spec = np.abs(np.fft.rfft(grid)) ** 2
    f = np.fft.rfftfreq(grid.size, 1 / 12800.0)
    assert spec[(f < 95) | (f > 505)].sum() < 1e-20 * spec.sum()
    t = np.arange(1000) / 12800.0
    assert np.allclose(base_acceleration(exc, t, grid, 12800.0), grid[:1000], rtol=1e-9, atol=1e-12)


def test_band_lines_and_dwell_table_follow_the_signal():
    """One band for the simulator's lines and the EMA's identification: the frequencies the signal runs at."""
    down = Excitation(kind="linear-sweep", amplitude_g=0.5, f0_hz=400.0, f1_hz=100.0, duration_s=2.0)
    t = np.linspace(0.0, 2.0, 201)
    assert band(down) == (100.0, 400.0) == (instantaneous_frequency(down, t).min(), instantaneous_frequency(down, t).max())
    lines = band_lines(down, 0.5)
    assert lines[0] == 100.0 and lines[-1] == pytest.approx(400.0) and np.allclose(np.diff(lines), 0.5)
    assert dwell_table(down) is None
    steps = Excitation(kind="stepped-sine", amplitude_g=1.0, frequencies_hz=(150.0, 100.0, 150.0), dwell_s=0.5,
                       duration_s=1.5)
    assert band(steps) == (100.0, 150.0)
    assert list(band_lines(steps, 0.5)) == [100.0, 150.0]  # its own frequencies, once each
    d = dwell_table(steps)
    mid = d["start_s"] + d["duration_s"] / 2
    assert np.array_equal(instantaneous_frequency(steps, mid), d["frequency_hz"])
    assert d["start_s"][-1] + d["duration_s"][-1] == pytest.approx(steps.duration_s)
