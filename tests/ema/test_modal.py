"""Accuracy targets of issue 3 on the exact base-excited sweep (1% noise, Hann 0.5 Hz, 2/3 overlap)."""

import numpy as np
import pytest

from hcdamp.ema import halfpower, modal

from .conftest import TRUE_F, TRUE_Z, nearest

#: method -> damping tolerance (issue 3); frequency within 0.05% for all.
TOL = {"lscf": 0.01, "circle": 0.02, "half-power": 0.03}


@pytest.fixture(scope="module")
def results(frf):
    return {m: modal.identify(frf, m) for m in TOL}


@pytest.mark.parametrize("method", list(TOL))
def test_accuracy_targets(results, method):
    md = results[method]
    k = nearest(md["frequency"].values, TRUE_F)
    f, z = md["frequency"].values[k], md["damping_ratio"].values[k]
    assert np.all(np.abs(f / TRUE_F - 1) < 5e-4)
    quiet = np.array([w == "" for w in md["warning"].values[k]])
    assert quiet.all(), md["warning"].values[k]  # nothing to warn about in this clean case
    assert np.all(np.abs(z / TRUE_Z - 1) < TOL[method]), z / TRUE_Z - 1


@pytest.mark.parametrize("method", list(TOL))
def test_intervals_bracket_estimates(results, method):
    md = results[method]
    for var in ("frequency", "damping_ratio"):
        lo, hi = md[f"{var}_ci"].values.T
        v = md[var].values
        assert np.all(lo <= v) and np.all(v <= hi) and np.all(hi > lo)


def test_lscf_finds_every_mode_automatically(results, modes):
    """The weak antisymmetric modes (peak modal constant 0.01) are found too, with no frequencies given."""
    md = results["lscf"]
    assert md.sizes["mode"] == modes.sizes["mode"]
    assert np.allclose(md["frequency"], modes["frequency"], rtol=5e-4)


def test_lscf_shapes_are_the_modal_constants(results, modes):
    md = results["lscf"]
    k = nearest(md["frequency"].values, TRUE_F)
    true = modes["modal_constant"].values[nearest(modes["frequency"].values, TRUE_F)]
    got = md["shape"].values[k]
    assert np.max(np.abs(got - true)) < 0.01 * np.abs(true).max()


def test_naive_half_power_fails_where_compensated_succeeds(frf, results):
    """Naive −3 dB on the raw transmissibility (background and neighbours left in, no resolution
    correction) misses the 3% target — the reason the compensation exists."""
    f = frf["frequency"].values
    h = frf["frf"].values[:, :, 0]
    errors = []
    for fn, zt in zip(TRUE_F, TRUE_Z):
        k = np.argmin(np.abs(f - fn))
        c = np.argmax(np.abs(h[k]))
        mag = np.abs(h[:, c]) * (2 * np.pi * f) ** 2  # undo the receptance division of estimate()
        errors.append(halfpower.estimate(mag, f, fn, zt)[1][0] / zt - 1)
    assert np.max(np.abs(errors)) > 0.03
