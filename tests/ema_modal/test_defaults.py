"""Defaults that cannot crash, and estimators that fail honestly (no number rather than a wrong one).

Each test reproduced a defect first:

* an FRF from ``hcdamp frf`` starts at 0 Hz; the default band then crashed every method with a
  LinAlgError (the residual terms and the mobility divide by f);
* an FRF whose window is "unknown" with ``nperseg`` 0 (from a Universal File) was refused;
* half-power and the circle fit returned their starting guess ζ = 0.01, with an interval, when
  they failed;
* on eight-mode cases at 5% noise the SDOF methods dropped well-separated modes that are only a
  shoulder of the mode indicator, and LSCF's automatic selection one of a close pair that its
  stabilization diagram holds.
"""

import json

import numpy as np
import pytest

from hcdamp.data.datasets.frf import make_frf
from hcdamp.data.errors import InputError
from hcdamp.ema import modal, resolution, synth
from hcdamp.ema.frf import estimate_frf
from hcdamp.ema.modes import to_json
from hcdamp.ema.netcdf import write_frf
from hcdamp.validation.cli import main

METHODS = modal.METHODS
#: The four excited modes of synth.default_modes (Table 3).
TRUE_F = np.array([162.7, 541.4, 601.3, 884.5])
TRUE_Z = np.array([0.0227, 0.0142, 0.0158, 0.0098])


@pytest.fixture(scope="module")
def from_zero():
    """FRF over 0-1280 Hz (the estimator's default: every line from 0 Hz) of a 100-1000 Hz sweep, 1% noise."""
    rec = synth.simulate_sweep(synth.default_modes(weak=False), fs=2560.0, duration=40.0, f0=100.0, f1=1000.0,
                               noise=0.01, seed=1)
    return estimate_frf(rec)


@pytest.mark.parametrize("method", METHODS)
def test_default_band_from_0hz(from_zero, method):
    """Was LinAlgError. The default band leaves out 0 Hz and the unexcited ends, says so, and finds the modes."""
    assert from_zero["frequency"].values[0] == 0.0
    md = modal.identify(from_zero, method, n_bootstrap=10)
    lo, hi = md.attrs["band"]
    assert 0 < lo and "0 Hz line" in md.attrs["band_note"]
    assert 90 < lo < 110 and 970 < hi < 1010, (lo, hi)  # the sweep's 100-1000 Hz, by coherence
    doc = to_json(md)
    assert doc["band_hz"] == [lo, hi] and doc["band_note"] == md.attrs["band_note"]
    for f0, z0 in zip(TRUE_F, TRUE_Z):
        k = int(np.argmin(np.abs(md["frequency"].values - f0)))
        assert abs(md["frequency"].values[k] / f0 - 1) < 1e-3
        assert abs(md["damping_ratio"].values[k] / z0 - 1) < 0.03 or md["warning"].values[k]


def test_explicit_band_with_0hz_and_cli(from_zero, tmp_path, capsys):
    """A band from 0 Hz is used without its 0 Hz line; the CLI on the default band exits 0 and notes the band."""
    md = modal.identify(from_zero, "half-power", (0.0, 1000.0), n_bootstrap=5)
    assert md.attrs["band"][0] > 0 and "0 Hz" in md.attrs["band_note"]
    path = tmp_path / "frf.nc"
    write_frf(from_zero, path)
    assert main(["modal", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert doc["band_hz"][0] > 0 and "0 Hz" in doc["band_note"]
    assert "0 Hz line" in captured.err


def test_degenerate_band_is_input_error(from_zero):
    """A band where the FRF is zero, or holds no resonance, is one InputError line, never a LinAlgError."""
    zero = from_zero.copy(deep=True)
    zero["frf"].values[:] = 0
    for method in METHODS:
        with pytest.raises(InputError):
            modal.identify(zero, method)
    with pytest.raises(InputError, match="usable lines"):
        modal.identify(from_zero, "lscf", (0.0, 5.0))


def test_unknown_window_skips_the_correction(from_zero):
    """Was "unknown window 'unknown': Parameter Nx=0 ...". A UFF-like FRF: no correction, said so, modes found."""
    uff = from_zero.copy()
    uff.attrs.update(window="unknown", nperseg=0)
    assert resolution.frf_kernel_variance(uff) is None
    md = modal.identify(uff, "circle", (120.0, 980.0), n_bootstrap=5)
    assert md.attrs["resolution_correction"] is False
    assert "not corrected" in md.attrs["resolution_note"]
    k = [int(np.argmin(np.abs(md["frequency"].values - f0))) for f0 in TRUE_F]
    assert np.allclose(md["frequency"].values[k], TRUE_F, rtol=1e-3)


def _accelerance(f, fn, zeta, a):
    """Exact accelerance columns Σ_r A_r ω²/(Ω_r² − ω² + 2iζ_rΩ_rω) (window "none")."""
    w, om = 2 * np.pi * f[:, None], 2 * np.pi * np.asarray(fn)[None]
    h = (w**2 / (om**2 - w**2 + 2j * np.asarray(zeta)[None] * om * w)) @ np.asarray(a)
    return make_frf(h[:, :, None], f, [f"{i + 1}Z" for i in range(h.shape[1])], ["1Z"], function="frf",
                    units="g/N", estimator="exact")


@pytest.mark.parametrize("method", ["half-power", "circle"])
def test_failed_sdof_estimate_is_null_with_reason(method, tmp_path, capsys):
    """Was ζ = 0.01000 (the starting guess) with an interval, exit 0. Lines 4 Hz apart, ζf = 0.05-0.3 Hz: the
    peaks are not resolved; every mode is listed, and a mode either fails (null, reason) or warns."""
    fn, zeta = [101.3, 253.7, 611.1], [0.0005] * 3
    frf = _accelerance(np.arange(4.0, 800.0, 4.0), fn, zeta, [[1, 0.5], [0.8, -0.6], [1.0, 1.0]])
    frf.attrs.update(schema="frf", schema_version=1)
    md = modal.identify(frf, method, n_bootstrap=10)
    assert all(np.min(np.abs(md["frequency"].values - f0)) < 4.0 for f0 in fn), md["frequency"].values
    z = md["damping_ratio"].values
    failed = ~np.isfinite(z)
    assert failed.any() or method == "circle"  # half-power finds no -3 dB points; the circle fit may, and warns
    assert not np.any(np.isclose(z[~failed], 0.01, rtol=1e-6)), "the starting guess is no estimate"
    for i in range(md.sizes["mode"]):
        if failed[i]:
            assert str(md["reason"].values[i]) and str(md["warning"].values[i]).startswith("failed: ")
            assert np.all(np.isnan(md["damping_ratio_ci"].values[i]))
        else:
            assert str(md["warning"].values[i]), "Δf = 8-80 ζf: a number must warn"
    doc = to_json(md)
    nulls = [m for m in doc["modes"] if m["damping_ratio"] is None]
    assert len(nulls) == failed.sum() and all(m["damping_ratio_ci"] is None and m["reason"] for m in nulls)
    json.dumps(doc, allow_nan=False)  # valid JSON: no NaN
    path = tmp_path / "frf.nc"
    write_frf(frf, path)
    assert main(["modal", str(path), "--method", method]) == 0
    out = capsys.readouterr().out
    assert out.count("zeta failed: ") == failed.sum() and "0.01000" not in out


def _eight_modes(seed):
    """Eight modes at 5% noise: a close pair (1.0-1.2 ζf apart, ζ = 0.010 each) and a well-separated pair ~33 Hz
    apart with bandwidths 2ζf of 13-20 Hz; the other four, the pairs' place and all shapes random per seed."""
    rng = np.random.default_rng(seed)
    fa = rng.uniform(390.0, 420.0)
    fb = rng.uniform(520.0, 545.0)
    fn = [rng.uniform(150, 190), rng.uniform(260, 300), fa, fa * (1 + 0.01 * rng.uniform(1.0, 1.2)),
          fb, fb + rng.uniform(31.0, 35.0), rng.uniform(680, 720), rng.uniform(820, 880)]
    zeta = [rng.uniform(0.008, 0.02), rng.uniform(0.008, 0.02), 0.010, 0.010,
            rng.uniform(13.0, 20.0) / (2 * fn[4]), rng.uniform(13.0, 20.0) / (2 * fn[5]),
            rng.uniform(0.008, 0.02), rng.uniform(0.008, 0.02)]
    model = synth.random_modes(fn, zeta, n_channels=8, seed=seed)
    rec = synth.simulate_sweep(model, fs=2560.0, duration=60.0, f0=100.0, f1=1000.0, noise=0.05, seed=seed)
    return np.array(fn), np.array(zeta), estimate_frf(rec, band=(120.0, 980.0))


@pytest.fixture(scope="module", params=[1, 7])  # seeds where peak picking alone dropped modes (tests/bench)
def eight(request):
    return _eight_modes(request.param)


@pytest.mark.parametrize("method", METHODS)
def test_eight_modes_none_dropped(eight, method):
    """Every true mode is listed (within 0.5%); the shoulder pair is estimated; LSCF resolves the close pair."""
    fn, zeta, frf = eight
    md = modal.identify(frf, method, n_bootstrap=10)
    f, z, w = md["frequency"].values, md["damping_ratio"].values, md["warning"].values
    for i, (f0, z0) in enumerate(zip(fn, zeta)):
        k = int(np.argmin(np.abs(f - f0)))
        if method != "lscf" and i in (2, 3):  # under one peak: its estimate (warned) or the null entry stands for it
            assert abs(f[k] / f0 - 1) < 0.015 and str(w[k]), f"{method}: {f0:.1f} Hz dropped or silent ({f})"
            continue
        assert abs(f[k] / f0 - 1) < 5e-3, f"{method}: {f0:.1f} Hz dropped ({f})"
        if i in (4, 5) or method == "lscf":
            assert np.isfinite(z[k]) and (abs(z[k] / z0 - 1) < 0.05 or w[k]), (method, f0, z[k], z0, w[k])
    if method != "lscf":  # the close pair under one peak: one estimate that warns, the other null with the reason
        near = np.abs(f - fn[2:4].mean()) < 0.015 * fn[2]
        assert near.sum() == 2 and np.isnan(z[near]).sum() == 1, (f[near], z[near])
