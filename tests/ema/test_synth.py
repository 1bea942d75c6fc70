"""The exact simulator against an independent ODE integration and the analytic FRF."""

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

from hcdamp.data.errors import InputError
from hcdamp.ema import synth


def test_time_response_matches_ode_integration():
    """One mode, no noise: the sampled response equals a tight RK45 integration of the ODE."""
    modes = synth.default_modes(weak=False).isel(mode=[0])
    fs, dur, f0, amp = 12800.0, 0.2, 150.0, 0.5
    f1 = f0 + 9.9 * dur  # the default sweep rate, 9.9 Hz/s, through the (1,1) resonance region
    rec = synth.simulate_sweep(modes, fs=fs, duration=dur, f0=f0, f1=f1, amplitude=amp, noise=0.0)
    om = 2 * np.pi * modes["frequency"].values[0]
    z = modes["damping_ratio"].values[0]
    a = modes["modal_constant"].values[0, 0]  # channel 1Z
    n = 2560  # 0.2 s

    def u(t):
        return amp * np.sin(synth.sweep_phase(t, f0, f1, dur))

    def rhs(t, y):
        return [y[1], -2 * z * om * y[1] - om**2 * y[0] - u(t)]

    t = np.arange(n) / fs
    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-14, method="DOP853")
    q, qd = sol.y
    qdd = -2 * z * om * qd - om**2 * q - u(t)
    expected = u(t) + a * qdd
    got = rec["accel"].sel(channel="1Z").values[:n].astype(float)
    # float32 storage limits the agreement to ~1e-7 of the signal
    assert np.max(np.abs(got - expected)) < 1e-6 * np.max(np.abs(expected)) + 1e-7


def test_welch_frf_of_sweep_matches_analytic_transmissibility(frf, modes):
    """Welch H1 (ema.frf; Hann, 0.5 Hz, 2/3 overlap) of the sweep reproduces T(f) to 1% of its peak
    inside the sweep (130-980 Hz: lines near the sweep's end are only partly excited), and at
    the (1,1) peak shows exactly the Hann smoothing of docs/theory.md (|H| lowered by σ²/(ζf)²)."""
    f = frf["frequency"].values
    sel = (f >= 130) & (f <= 980)
    h = frf["frf"].values[sel, :, 0].T
    t = synth.transmissibility(modes, f[sel]).values[:, :, 0].T
    assert np.max(np.abs(h - t) / np.abs(t).max(axis=1, keepdims=True)) < 0.01
    k = np.argmin(np.abs(f[sel] - 162.7))
    drop = 1 - np.abs(h[0, k]) / np.abs(t[0, k])
    theory = (0.5**2 / 3) / (0.0227 * 162.7) ** 2  # σ²/b², σ² = Δf²/3
    assert drop == pytest.approx(theory, rel=0.15)


def test_default_participation_and_static_limit(modes):
    """Modal constant at the centre = (Γ²/M)/<ψ> for the (1,1) mode; T -> 1 at low frequency."""
    a = modes["modal_constant"].sel(channel="1Z").values
    assert a[0] == pytest.approx(0.50 * np.pi**2 / 4, rel=1e-12)
    t = synth.transmissibility(modes, [1e-3]).values
    assert np.allclose(t, 1.0, atol=1e-9)


def test_bad_input():
    with pytest.raises(InputError):
        synth.simulate_sweep(f1=7000.0, duration=1.0)
    bad = synth.default_modes().copy()
    bad["damping_ratio"] = xr.full_like(bad["damping_ratio"], -0.1)
    with pytest.raises(InputError):
        synth.transmissibility(bad, [100.0])
