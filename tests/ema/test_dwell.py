"""Sine-dwell FRFs against the exact steady state of a force-excited 2-DOF chain.

The responses are the exact continuous solution of the chain (mass, stiffness and
damping of :mod:`tests.ema.test_force_frf`) under a phase-continuous stepped sine,
sampled: particular (steady-state) solution plus the homogeneous transient left by
each step, both in closed form (eigen-decomposition of the state matrix).  After the
transient the first harmonic ratio is the continuous accelerance
-ω² (K - ω²M + iωC)⁻¹ exactly; what is left of the transient after the settling,
e^(-σ t_settle) with σ the slowest decay rate, bounds the error.
"""

import json

import numpy as np
import pytest

from hcdamp import ema
from hcdamp.data.errors import InputError
from hcdamp.ema import dwell
from tests.ema.test_force_frf import C, FS, K, M, _continuous_accelerance, _state_space

FREQS = np.array([30.0, 50.0, 62.0, 67.0, 72.0, 100.0, 146.0, 200.0])
DWELL_S = 1.0


def _stepped_sine(freqs, dwell_s, amp=10.0, fs=FS):
    """Exact sampled response (2, n) m/s² and force (n,) N of a phase-continuous stepped sine."""
    a, b, c, d = _state_space()
    lam, vec = np.linalg.eig(a)
    inv = np.linalg.inv(vec)
    n_per = int(round(dwell_s * fs))
    x0, phase = np.zeros(4, dtype=complex), 0.0
    force, resp = [], []
    for f in freqs:
        w = 2 * np.pi * f
        tau = np.arange(n_per + 1) / fs
        xp_amp = np.linalg.solve(1j * w * np.eye(4) - a, b[:, 0]) * amp  # F = amp Im(e^{i(phase + w tau)})
        xp = np.imag(np.outer(np.exp(1j * (phase + w * tau)), xp_amp))  # (n, 4)
        xh = (vec @ (np.exp(np.outer(lam, tau)) * (inv @ (x0 - xp[0]))[:, None])).T.real
        x = xp + xh
        fo = amp * np.sin(phase + w * tau)
        resp.append((x @ c.T + fo[:, None] * d.T)[:-1])
        force.append(fo[:-1])
        x0, phase = x[-1].astype(complex), phase + w * dwell_s
    return np.vstack(resp).T, np.concatenate(force)


def _rec(resp, force, freqs=FREQS, dwell_s=DWELL_S, attrs=True):
    rec = ema.make_recording(np.vstack([resp, force]), ["1Z", "2Z", "shaker"], FS, unit=["m/s2", "m/s2", "N"],
                             is_reference=[False, False, True])
    if attrs:
        rec.attrs.update(dwell.schedule_attrs(dwell.schedule(freqs, np.arange(freqs.size) * dwell_s,
                                                             np.full(freqs.size, dwell_s))))
    return rec


@pytest.fixture(scope="module")
def stepped():
    return _stepped_sine(FREQS, DWELL_S)


def _slowest_decay():
    return np.min(-np.linalg.eigvals(_state_space()[0]).real)  # 1/s


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_dwell_frf_is_the_exact_steady_state(stepped):
    """Recording with dwell attrs: estimate_frf dispatches to the dwell estimator; error < transient left."""
    resp, force = stepped
    ds = ema.estimate_frf(_rec(resp, force))
    assert ds.attrs["estimator"] == "sine-dwell" and ds.attrs["function"] == "accelerance"
    np.testing.assert_array_equal(ds["frequency"].values, FREQS)
    exact = _continuous_accelerance(FREQS)
    err = np.abs(ds["frf"].values[:, :, 0] / exact - 1)
    # transient left after half a dwell, relative to the steady state: e^(-sigma t) times the
    # ratio of the resonant to the local response (< 1/(2 zeta) = 12) -> bound 20 e^(-sigma t)
    bound = 20 * np.exp(-_slowest_decay() * 0.5 * DWELL_S) + 1e-5  # + float32 samples
    assert np.all(err < bound), (err.max(), bound)
    assert err.max() < 1e-3
    assert np.all(ds["coherence"].values > 0.999) and np.all(ds["harmonic_distortion"].values < 1e-3)
    assert np.abs(ds["unsteady"].values).max() < 1e-3
    assert np.all(ds["n_cycles"].values == np.floor(FREQS * DWELL_S / 2))
    # mobility and receptance from the same phasors
    mob = ema.estimate_frf(_rec(resp, force), frf_type="receptance")
    w = 2 * np.pi * FREQS
    np.testing.assert_allclose(mob["frf"].values[:, :, 0], -exact / (w**2)[:, None], rtol=bound)


def test_without_settling_the_transient_shows(stepped):
    """Keeping the step's transient (settle 0) costs accuracy near the lightly damped mode."""
    resp, force = stepped
    exact = _continuous_accelerance(FREQS)
    with pytest.warns(RuntimeWarning, match=r"sine dwell not steady at \d+ of 8 dwells"):
        raw = ema.estimate_frf(_rec(resp, force), settle_fraction=0.0)
    assert np.abs(raw["unsteady"].values).max() > dwell.STEADY_TOLERANCE
    err = np.abs(raw["frf"].values[:, :, 0] / exact - 1)
    assert err.max() > 10 * np.abs(ema.estimate_frf(_rec(resp, force))["frf"].values[:, :, 0] / exact - 1).max()


def test_harmonic_distortion_of_a_cubic_response():
    """y = x + e x³ of a unit sine: third harmonic e/4 over a first harmonic 1 + 3e/4."""
    fs, f, eps = 4096.0, 50.0, 0.2
    t = np.arange(int(2 * fs)) / fs
    x = np.sin(2 * np.pi * f * t)
    rec = ema.make_recording(np.vstack([x + eps * x**3, x]), ["1Z", "base"], fs)
    sched = dwell.schedule([f], [0.0], [2.0])
    ds = ema.estimate_frf(rec, dwells=sched)
    assert ds.attrs["function"] == "transmissibility" and ds.attrs["units"] == "g/g"
    assert ds["frf"].values[0, 0, 0] == pytest.approx(1 + 3 * eps / 4, rel=1e-6)
    assert float(ds["harmonic_distortion"].sel(channel="1Z").values[0]) == pytest.approx((eps / 4) / (1 + 3 * eps / 4), rel=1e-5)


def test_short_dwells_are_refused_with_the_numbers(stepped, rng_seed):
    resp, force = stepped
    sched = dwell.schedule([30.0], [0.0], [0.5])
    with pytest.raises(InputError, match=r"dwell at 30 Hz of 0.5 s leaves 7 whole cycles after the first 50% "
                                         r"discarded as transient; the sine-dwell FRF needs 10 \(a dwell of at "
                                         r"least 0.667 s\)"):
        ema.estimate_frf(_rec(resp, force, attrs=False), dwells=sched)
    noise = np.random.default_rng(rng_seed(1)).standard_normal(force.size)  # no noise draw is a sine
    with pytest.raises(InputError, match=r"no dwell schedule, and .*; give the dwell schedule: --dwells FILE.csv"):
        ema.estimate_frf(_rec(resp, noise, attrs=False), method="sine-dwell")
    with pytest.raises(InputError, match="applies to the sine-dwell method, not to welch"):
        ema.estimate_frf(_rec(resp, force, attrs=False), dwells=sched, method="welch")
    late = dwell.schedule([30.0], [7.5], [1.0])
    with pytest.raises(InputError, match="ends at 8.5 s, after the recording's 8 s"):
        ema.estimate_frf(_rec(resp, force, attrs=False), dwells=late)


def test_wrong_schedule_gives_nan_with_a_warning(stepped):
    resp, force = stepped
    wrong = dwell.schedule(FREQS * 1.1, np.arange(FREQS.size) * DWELL_S, np.full(FREQS.size, DWELL_S))
    with pytest.warns(RuntimeWarning, match="is not a sine at the dwell frequency"):
        ds = ema.estimate_frf(_rec(resp, force, attrs=False), dwells=wrong)
    assert np.isnan(ds["frf"].values).all()


def test_cli_dwells_file(stepped, tmp_path, capsys):
    from hcdamp.validation.cli import main

    resp, force = stepped
    nc, out = tmp_path / "dwell.nc", tmp_path / "frf.nc"
    ema.write_recording(_rec(resp, force, attrs=False), nc)
    sched = tmp_path / "dwells.csv"
    sched.write_text("frequency_hz,start_s,duration_s\n" + "".join(f"{f},{i * DWELL_S},{DWELL_S}\n"
                                                                  for i, f in enumerate(FREQS)))
    assert main(["frf", str(nc), "-o", str(out), "--dwells", str(sched), "--frf-type", "mobility", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["estimator"] == "sine-dwell" and summary["lines"] == FREQS.size
    got = ema.read_frf(out)
    w = 2 * np.pi * FREQS
    np.testing.assert_allclose(got["frf"].values[:, :, 0], _continuous_accelerance(FREQS) / (1j * w)[:, None],
                               rtol=1e-3)
    assert got.attrs["units"] == "(m/s)/N" and "residual" in got and "harmonic_distortion" in got
    bad = tmp_path / "bad.csv"
    bad.write_text("freq,start_s,duration_s\n1,0,1\n")
    assert main(["frf", str(nc), "-o", str(tmp_path / "x.nc"), "--dwells", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.csv: dwell schedule needs columns frequency_hz,start_s,duration_s" in err and "\n" not in err


def test_netcdf_recording_keeps_its_schedule_and_frf_dispatches(stepped, tmp_path, capsys):
    """A recording written with dwell attrs is estimated per dwell by plain 'hcdamp frf'."""
    from hcdamp.validation.cli import main

    resp, force = stepped
    nc, out = tmp_path / "rec.nc", tmp_path / "frf.nc"
    ema.write_recording(_rec(resp, force), nc)
    back = ema.open_recording(nc)
    assert dwell.has_schedule(back) and list(back.attrs["dwell_frequencies_hz"]) == list(FREQS)
    back.close()
    assert main(["frf", str(nc), "-o", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["estimator"] == "sine-dwell" and summary["function"] == "accelerance"
    assert summary["resolution_hz"] is None and summary["n_averages"] == 15
    np.testing.assert_allclose(ema.read_frf(out)["frf"].values[:, :, 0], _continuous_accelerance(FREQS), rtol=1e-3)
    # forcing Welch on it: the 8 s record at 0.5 Hz is fine, and says so
    assert main(["frf", str(nc), "-o", str(tmp_path / "w.nc"), "--method", "welch", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["estimator"] == "H1"


def test_csv_round_trip_keeps_the_schedule(stepped, tmp_path):
    resp, force = stepped
    path = tmp_path / "rec.csv"
    ema.write_recording_csv(_rec(resp, force), path)
    assert "# dwell_starts_s: 0 1 2 3 4 5 6 7" in path.read_text()[:2000]
    back = ema.read_recording_csv(path)
    np.testing.assert_array_equal(back.attrs["dwell_frequencies_hz"], FREQS)
    assert ema.estimate_frf(back).attrs["estimator"] == "sine-dwell"
    text = path.read_text().replace("# dwell_durations_s:", "# other:")
    (tmp_path / "part.csv").write_text(text)
    with pytest.raises(InputError, match="part.csv: dwell schedule comments need all of"):
        ema.read_recording_csv(tmp_path / "part.csv")


@pytest.mark.parametrize("noise", [0.0, 0.01, 0.03])
def test_schedule_detected_from_the_reference(stepped, noise, rng_seed):
    """No schedule given: detected from the force's zero crossings, same FRF as with the schedule."""
    resp, force = stepped
    rng = np.random.default_rng(rng_seed(8))
    noisy = force + noise * np.std(force) * rng.standard_normal(force.size)
    ds = ema.estimate_frf(_rec(resp, noisy, attrs=False), method="sine-dwell")
    assert ds.attrs["dwell_schedule"].startswith("detected")
    np.testing.assert_allclose(ds["frequency"].values, FREQS, rtol=1e-5 + 5e-3 * noise)
    exact = _continuous_accelerance(FREQS)
    assert np.abs(ds["frf"].values[:, :, 0] / exact - 1).max() < 1e-3 + 0.5 * noise


def test_detection_refuses_a_sweep():
    fs = 2048.0
    t = np.arange(int(4 * fs)) / fs
    sweep = np.sin(2 * np.pi * (50 * t + 25 * t**2))  # 50 -> 250 Hz: slowly changing: refused by the fit residual
    rec = ema.make_recording(np.vstack([sweep, sweep]), ["1Z", "base"], fs)
    with pytest.raises(InputError, match="no dwell schedule, and .*give the dwell schedule"):
        ema.estimate_frf(rec, method="sine-dwell")
