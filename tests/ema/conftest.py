"""Shared test data of the EMA tests.

Recordings and FRFs: base-excited SDOF/2-DOF systems simulated exactly.

The systems are discretised exactly for piecewise-linear input (first-order hold,
``scipy.signal.cont2discrete(method="foh")``), so the discrete transfer function
(``scipy.signal.freqz``) is the exact FRF of what is simulated.

Modal identification: the paper's four excited modes in one 100 s sweep (simulated once per
session).
"""

import numpy as np
import pytest
import scipy.signal as ss

from hcdamp import ema
from hcdamp.ema import synth
from hcdamp.ema.frf import estimate_frf


def base_excited(n_modes_fn, zetas, shares):
    """Continuous state space from base acceleration to absolute acceleration of one point.

    Modal coordinates q_k obey q̈ + 2ζΩq̇ + Ω²q = −Γ_k a_b and the response is
    a_b + Σ φ_k q̈_k; `shares` are the products φ_k Γ_k (a single mode with share 1 is
    the SDOF transmissibility (2ζΩs + Ω²)/(s² + 2ζΩs + Ω²)).
    """
    n = len(n_modes_fn)
    a = np.zeros((2 * n, 2 * n))
    b = np.zeros((2 * n, 1))
    c = np.zeros((1, 2 * n))
    for k, (fn, z, s) in enumerate(zip(n_modes_fn, zetas, shares)):
        w = 2 * np.pi * fn
        a[2 * k, 2 * k + 1] = 1.0
        a[2 * k + 1, 2 * k] = -w * w
        a[2 * k + 1, 2 * k + 1] = -2 * z * w
        b[2 * k + 1, 0] = -1.0
        # absolute acceleration: a_b + Σ s_k q̈_k = a_b + Σ s_k(−ω²q − 2ζωq̇ − a_b)
        c[0, 2 * k] = -s * w * w
        c[0, 2 * k + 1] = -s * 2 * z * w
    d = np.array([[1.0 - sum(shares)]])
    return a, b, c, d


def discrete(system, fs):
    """Exact (FOH) discretisation as transfer-function coefficients (b, a)."""
    ad, bd, cd, dd, _ = ss.cont2discrete(system, 1.0 / fs, method="foh")
    b, a = ss.ss2tf(ad, bd, cd, dd)
    return b[0], a


@pytest.fixture
def simulate():
    """Return ``simulate(base, fs, fn, zeta, share=...)`` -> absolute response acceleration."""

    def run(base, fs, fn, zeta, share=None):
        fn, zeta = np.atleast_1d(fn), np.atleast_1d(zeta)
        share = np.ones(fn.size) if share is None else np.atleast_1d(share)
        b, a = discrete(base_excited(fn, zeta, share), fs)
        return ss.lfilter(b, a, base)

    return run


@pytest.fixture
def exact_frf():
    """Return ``exact_frf(freqs, fs, fn, zeta, share=...)``: the simulated system's FRF."""

    def run(freqs, fs, fn, zeta, share=None):
        fn, zeta = np.atleast_1d(fn), np.atleast_1d(zeta)
        share = np.ones(fn.size) if share is None else np.atleast_1d(share)
        b, a = discrete(base_excited(fn, zeta, share), fs)
        return ss.freqz(b, a, worN=np.asarray(freqs), fs=fs)[1]

    return run


@pytest.fixture
def small_recording(rng_seed):
    """A 3-channel random recording (2 responses + base), 2048 Hz, 8 s, mixed units."""
    rng = np.random.default_rng(rng_seed(7))
    fs = 2048.0
    data = rng.standard_normal((3, int(8 * fs))).astype(np.float32)
    return ema.make_recording(data, ["1Z", "2Z", "base"], fs, unit=["g", "g", "m/s2"], node=[1, 2, 100],
                              is_reference=[False, False, True], x=[0.0, 0.1, np.nan], y=[0.0, 0.2, np.nan],
                              excitation="random", start_timestamp="2024-05-02T10:00:00")

BAND = (120.0, 1000.0)
#: The paper's four excited modes (Table 3).
TRUE_F = np.array([162.7, 541.4, 601.3, 884.5])
TRUE_Z = np.array([0.0227, 0.0142, 0.0158, 0.0098])


@pytest.fixture(scope="session")
def modes():
    return synth.default_modes()


@pytest.fixture(scope="session")
def sweep(modes, rng_seed):
    """100 s exact sweep, 10-1000 Hz, 0.5 g, 13 channels + base, 1% noise."""
    return synth.simulate_sweep(modes, duration=100.0, noise=0.01, seed=rng_seed(1))


@pytest.fixture(scope="session")
def frf(sweep):
    """Hann, 0.5 Hz, 2/3 overlap H1 transmissibilities in 120-1000 Hz."""
    return estimate_frf(sweep, band=BAND)


def nearest(values, targets):
    """Index of the value nearest each target."""
    values = np.asarray(values)
    return np.array([int(np.argmin(np.abs(values - t))) for t in targets])
