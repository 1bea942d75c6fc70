"""Tests of the L1 variants explaining the gap to Table 5 (validation/studies/representation.py)."""

from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

from hcdamp.data import load_bare_modes
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.surrogate import particle_mass_kg
from hcdamp.validation.studies import representation as R


@pytest.fixture(scope="module")
def setup():
    # 1 Hz lines: the resonance iteration picks amplitudes by line, the damping comes from the eigenproblem
    return R.paper_setup(resolution_hz=1.0)


@pytest.fixture(scope="module")
def linear_bed():
    """Constant mu, kappa (a linear viscous bed like 75% fill at 2-3 g): isolates the acting mass."""
    return R.constant_map(0.75, 0.3, 0.6)


@pytest.fixture(scope="module")
def linear_sweep(setup, linear_bed):
    return R.acting_cells_sweep(setup, [0.75], (25, 400, 1600, 2400), maps=[linear_bed])


def test_bare_limit_is_table3(setup, linear_bed):
    r = R.l1_modes(setup, linear_bed, acting_cells=0)
    t3 = load_bare_modes()
    order = [list(t3.label.values).index(lab) for lab in r.label.values]
    np.testing.assert_allclose(r.damping_ratio.values, t3.damping_ratio.values[order], rtol=1e-9)
    np.testing.assert_allclose(r.frequency.values, t3.frequency.values[order], rtol=0.05)
    assert r.attrs["acting_mass_kg"] == 0.0


def test_damping_monotone_in_acting_mass_at_fixed_kappa(linear_sweep):
    # (1,1), (3,1), (3,3): more damped mass, more damping.  Not (1,3): the mass at the centre splits the
    # near-degenerate (3,1)/(1,3) pair and the (1,3)-like combination puts a node line through the patch.
    sel = [lab != "(1,3)" for lab in linear_sweep.label.values]
    z = linear_sweep.damping_ratio.isel(fill=0, mode=sel).transpose("acting_cells", "mode").values
    assert np.all(np.diff(z, axis=0) > 0), z
    f = linear_sweep.rigid_frequency.isel(fill=0).transpose("acting_cells", "mode").values
    assert np.all(np.diff(f, axis=0) < 0)  # more acting mass, lower rigid frequencies
    # the acting mass is stated: 2400 cells x 27 spheres at 75%
    assert linear_sweep.acting_mass_kg.values[0, -1] == pytest.approx(2400 * 27 * particle_mass_kg("acrylic"), rel=1e-12)


def test_small_acting_mass_is_first_order_perturbation(linear_sweep):
    # light damped mass: zeta = zeta_0 + kappa mu_modal / 2 to first order (mode (1,1), well separated)
    r = linear_sweep.isel(fill=0, acting_cells=0, mode=0)
    predicted = float(r.bare_damping) + 0.5 * 0.6 * float(r.modal_mass_ratio)
    assert float(r.damping_ratio) == pytest.approx(predicted, rel=0.03)


def test_match_acting_cells_known_answer():
    n = np.array([0.0, 100.0, 400.0, 2400.0])
    z = np.array([0.02, 0.03, 0.05, 0.2])[None, :, None] * np.ones((1, 1, 3))
    ds = xr.Dataset(
        {"damping_ratio": (("fill", "acting_cells", "mode"), z),
         "exp": (("fill", "mode"), [[0.05, 0.3, 0.01]]), "comp": (("fill", "mode"), [[np.nan] * 3])},
        coords={"fill": [0.75], "acting_cells": n, "mode": [1, 2, 3], "label": ("mode", ["a", "b", "c"]),
                "acting_mass_kg": (("fill", "acting_cells"), n[None] * 1e-4)},
        attrs={"cells_per_patch": 2400},
    )
    m = R.match_acting_cells(ds, "exp")
    assert m.acting_cells.values[0, 0] == pytest.approx(400.0)
    assert m.acting_mass_kg.values[0, 0] == pytest.approx(0.04)
    assert list(m.status.values[0]) == ["match", "below", "above"]
    assert np.isnan(m.acting_cells.values[0, 1:]).all()
    assert list(R.match_acting_cells(ds, "comp").status.values[0]) == ["no value"] * 3


def test_paper_error_known_answer():
    ds = xr.Dataset({"damping_ratio": (("fill", "mode"), [[0.02, 0.03], [0.05, 0.01]]),
                     "exp": (("fill", "mode"), [[0.01, 0.03], [np.nan, 0.02]])})
    e = R.paper_error(ds, "exp")
    assert float(e.mean_abs_error) == pytest.approx((1.0 + 0.0 + 0.5) / 3)
    assert float(e.max_abs_error) == pytest.approx(1.0)
    assert int(e["count"]) == 3
    with pytest.raises(InputError):
        R.paper_error(ds, "test")


def test_frequency_independent_map_keeps_one_column():
    from hcdamp.dem.coupling.surrogate import DescribingFunction, load_map

    m = load_map(0.75)
    fi = R.frequency_independent_map(m)
    ref = m.sel(frequency=m.frequency.values[0])
    for name in ("mass_ratio", "damping_ratio", "damping_ratio_ci"):
        np.testing.assert_array_equal(fi[name].values, ref[name].broadcast_like(m[name]).transpose(*m[name].dims).values)
    v, _ = DescribingFunction(fi).dynamic_mass_ratio(np.array([1.0, 2.2, 5.5]), np.array([200.0, 600.0, 900.0]))
    w, _ = DescribingFunction(m).dynamic_mass_ratio(np.array([1.0, 2.2, 5.5]), m.frequency.values[0])
    np.testing.assert_allclose(v, w, rtol=1e-12)
    with pytest.raises(InputError):
        R.frequency_independent_map(m, reference_hz=333.0)


def test_paper_literal_cells():
    np.testing.assert_allclose(R.paper_literal_cells([0.05, 0.025]), [175.0, 700.0])


def test_mode_outside_band_warns(setup, linear_bed):
    narrow = replace(setup, frequency_hz=np.arange(100.0, 300.0, 1.0))
    with pytest.warns(RuntimeWarning, match="did not settle"):
        r = R.l1_modes(narrow, linear_bed)
    assert not r.resolved.values[1:].any()


def test_bad_input(setup, linear_bed):
    with pytest.raises(InputError):
        R.l1_modes(setup, linear_bed, acting_cells=2401)
    with pytest.raises(InputError):
        R.l1_modes(setup, linear_bed, acting_cells=-1)
    with pytest.raises(InputError):
        R.paper_literal_cells(0.0)
    with pytest.raises(InputError):
        R.acting_cells_sweep(setup, [0.75], (400, 100), maps=[linear_bed])
    with pytest.raises(InputError):
        R.acting_cells_sweep(setup, [0.75, 0.5], (100, 400), maps=[linear_bed])
    with pytest.raises(InputError):
        R.contact_comparison(setup, {"a": linear_bed, "b": R.constant_map(0.5, 1.0, 0.0)})
    with pytest.raises(InputError):
        R.amplitude_sweep(setup, (0.0,), map_ds=linear_bed)
    with pytest.raises(InputError):
        R.constant_map(0.75, -1.0, 0.1)
    with pytest.raises(InputError):
        R.paper_setup(f_lo_hz=500.0, f_hi_hz=100.0)
