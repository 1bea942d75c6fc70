"""Model updating: recovery of known parameters, pairing by label, the Table 3 fit, bad input."""

import numpy as np
import pytest

from hcdamp.data import load_bare_modes, load_plate
from hcdamp.data.errors import InputError
from hcdamp.dem.plate import build_plate, solve_modes, update_plate

MESH = "20x18"


def test_recovers_known_perturbed_parameters():
    truth = load_plate(gxz_pa=1.85e8 * 1.25, gyz_pa=0.89e8 * 0.8, face_youngs_modulus_pa=72e9 * 1.05)
    ds = solve_modes(build_plate(truth, mesh=MESH), count=6)
    r = update_plate(ds.frequency.values, ds.label.values, mesh=MESH)
    assert r.success
    np.testing.assert_allclose(r.parameters.change.values, [0.25, -0.2, 0.05], atol=2e-3)
    assert np.abs(r.frequencies.residual).max() < 1e-5
    assert r.props.gxz_pa == pytest.approx(truth.gxz_pa, rel=2e-3)


def test_pairs_by_label_not_by_index():
    """Measured modes given out of order still pair with the right model modes."""
    truth = load_plate(gyz_pa=0.89e8 * 1.3)
    ds = solve_modes(build_plate(truth, mesh=MESH), count=6)
    order = [5, 0, 3, 1, 4, 2]
    r = update_plate(ds.frequency.values[order], ds.label.values[order], params=("gyz",), mesh=MESH)
    assert r.parameters.change.values[0] == pytest.approx(0.3, abs=2e-3)
    np.testing.assert_allclose(r.frequencies.fitted.values, ds.frequency.values[order], rtol=1e-5)


def test_parameter_at_bound_is_flagged():
    """Where updating breaks: a target out of reach pins the parameter to its bound and says so."""
    with pytest.warns(UserWarning, match="ef stopped at its bound"):
        r = update_plate([120.0], ["(1,1)"], params=("ef",), mesh="10x8", bounds_factor=1.2)
    assert bool(r.parameters.at_bound.values[0])
    assert r.frequencies.residual.values[0] > 0.05


def test_implausible_change_is_flagged():
    with pytest.warns(UserWarning, match="implausible"):
        r = update_plate([166.0 * 1.5], ["(1,1)"], params=("ef",), mesh="10x8")
    assert r.parameters.change.values[0] > 0.5


def test_table3_fit_reduces_residuals():
    t3 = load_bare_modes()
    r = update_plate(t3.frequency.values, t3.label.values, mesh="28x26")
    assert np.abs(r.frequencies.residual).max() < np.abs(r.frequencies.initial_residual).max()
    assert np.abs(r.frequencies.residual).max() < 0.015


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(measured_hz=[160.0, 540.0], labels=["(1,1)"]), "labels"),
        (dict(measured_hz=[160.0], labels=["(1,1)"], params=("gzz",)), "unknown update parameters"),
        (dict(measured_hz=[160.0, 170.0], labels=["(1,1)", "(1,1)"]), "distinct"),
        (dict(measured_hz=[160.0, -5.0], labels=["(1,1)", "(3,1)"]), "positive"),
        (dict(measured_hz=[160.0], labels=["(1,1)"], params=("gxz", "gyz")), "cannot be fitted"),
        (dict(measured_hz=[160.0, 540.0], labels=["(1,1)", "(3,1)"], params=("kr",)), "edge"),
        (dict(measured_hz=[160.0], labels=["(1,1)"], params=("ef",), bounds_factor=0.5), "bounds"),
    ],
)
def test_bad_input_is_input_error(kwargs, match):
    with pytest.raises(InputError, match=match):
        update_plate(mesh="6x6", **kwargs)


def test_label_absent_from_model_is_input_error():
    with pytest.raises(InputError, match=r"\(9,9\)"):
        update_plate([160.0], ["(9,9)"], params=("ef",), mesh="8x8")
