"""Shared synthetic data for the modal-identification tests (simulated once per session)."""

import numpy as np
import pytest

from hcdamp.ema import synth
from hcdamp.ema.frf import estimate_frf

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
