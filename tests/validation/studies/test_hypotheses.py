"""The hypotheses study: its estimators on known answers, and the hypotheses' inputs reaching L1."""

import numpy as np
import pytest
import xarray as xr

from hcdamp.validation.studies import hypotheses as H


def _sdof_frf(zeta, fn=200.0, df=0.05, band=(100.0, 300.0)):
    """Absolute transmissibility of a base-excited linear SDOF, in the FRF schema (one sensor)."""
    f = np.arange(band[0], band[1] + 1e-9, df)
    w, om = 2 * np.pi * f, 2 * np.pi * fn
    t = (om**2 + 2j * zeta * om * w) / (om**2 - w**2 + 2j * zeta * om * w)
    return xr.Dataset({"frf": (("frequency", "response", "reference"), t[:, None, None])},
                      coords={"frequency": f, "response": ["s0"], "reference": ["base"]})


def _peak_t(zeta):
    """Closed-form peak |T| of a base-excited SDOF: at r^2 = (sqrt(1 + 8 zeta^2) - 1) / (4 zeta^2)."""
    r2 = (np.sqrt(1 + 8 * zeta**2) - 1) / (4 * zeta**2)
    return np.sqrt((1 + 4 * zeta**2 * r2) / ((1 - r2) ** 2 + 4 * zeta**2 * r2))


@pytest.mark.parametrize("zeta", [0.02, 0.05, 0.15])
def test_peak_equivalent_of_a_linear_sdof(zeta):
    """Within 1% of zeta up to 0.05; beyond, the O(zeta^2) departure of T_peak from 1/(2 zeta) (closed form)."""
    bare, loaded = _sdof_frf(0.01), _sdof_frf(zeta)
    bands = np.array([[100.0, 300.0]])
    z, sensor = H.peak_equivalent(H.peak_transmissibility(loaded, bands), H.peak_transmissibility(bare, bands),
                                  [0.01])
    assert sensor[0] == 0
    assert z[0] == pytest.approx(0.01 * _peak_t(0.01) / _peak_t(zeta), rel=1e-3)
    if zeta <= 0.05:
        assert z[0] == pytest.approx(zeta, rel=0.01)


@pytest.mark.parametrize("zeta", [0.02, 0.05])
def test_half_power_peak_of_a_linear_sdof_is_its_damping(zeta):
    """On |T| of an SDOF the -3 dB bandwidth gives zeta to O(zeta^2) (the numerator's 2i zeta term)."""
    z, why = H.half_power_peak(_sdof_frf(zeta), np.array([[100.0, 300.0]]), [0])
    assert why == [""]
    assert z[0] == pytest.approx(zeta, rel=0.02)


def test_half_power_peak_says_why_when_a_point_is_outside_the_band():
    z, why = H.half_power_peak(_sdof_frf(0.05), np.array([[195.0, 300.0]]), [0])
    assert np.isnan(z[0]) and "outside the band" in why[0]


def test_mode_bands_split_at_geometric_means_and_clip():
    b = H.mode_bands([400.0, 100.0, 900.0], 80.0, 1000.0)
    assert b[1] == pytest.approx([80.0, 200.0])  # 100^2/200 = 50, clipped to 80
    assert b[0] == pytest.approx([200.0, 600.0])
    assert b[2] == pytest.approx([600.0, 1000.0])  # 900^2/600 = 1350, clipped


def test_pick_mode_refuses_a_starting_guess():
    modes = xr.Dataset({"frequency": ("mode", [150.0, 200.0]), "damping_ratio": ("mode", [0.01, 0.03]),
                        "warning": ("mode", np.array(["the estimate failed in every iteration; the damping ratio "
                                                      "reported is only the starting guess 0.01", ""], dtype=object))})
    f, z, why = H.pick_mode(modes, 155.0, (120.0, 180.0))
    assert np.isnan(z) and "failed in every iteration" in why
    assert H.pick_mode(modes, 190.0, (170.0, 230.0))[1] == 0.03
    assert "no estimate" in H.pick_mode(modes, 500.0, (400.0, 600.0))[2]


def test_hypotheses_are_declared_with_their_stated_inputs():
    assert H.H1.base_accel_g == pytest.approx(0.5 * np.sqrt(2))
    assert H.H2.acting_fraction * 2400 == pytest.approx(342.857, abs=1e-3)
    assert H.H3_MODULUS_SCALE == pytest.approx((0.5e-6 / np.sqrt(20e-9 * 50e-9)) ** 0.75)
    for h in H.HYPOTHESES.values():
        H.check_hypothesis(h)


@pytest.fixture(scope="module")
def scored():
    from hcdamp.validation.studies.representation import l1_modes, paper_setup
    from hcdamp.dem.coupling.surrogate import load_map

    setup = paper_setup(resolution_hz=1.0)
    ds = H.score_hypotheses(setup, [H.H0, H.H2, H.H3], fills=(0.75,), estimators=("linearised", "peak-equivalent"))
    return setup, ds, l1_modes(setup, load_map(0.75))


def test_h0_is_todays_l1_and_h2_acts_with_a_seventh_of_the_mass(scored):
    setup, ds, today = scored
    h0 = ds["damping_ratio"].sel(hypothesis="H0", fill=0.75, estimator="linearised").values
    np.testing.assert_allclose(h0, today["damping_ratio"].values, rtol=1e-9)
    cells = ds["acting_cells"].to_series()
    assert cells["H2"] / cells["H0"] == pytest.approx(1 / 7)
    # a seventh of the mass: the frequency drop by added mass shrinks (particles lower every mode)
    f = ds["frequency"].sel(fill=0.75)
    assert (f.sel(hypothesis="H2") > f.sel(hypothesis="H0")).all()


def test_a_hypothesis_without_its_map_is_counted_missing_not_scored(scored):
    _, ds, _ = scored
    table = H.hypothesis_table(ds).sel(hypothesis="H3", target="exp")
    assert (table["count"] == 0).all() and (table["missing"] == 4).all()
    assert "no stiffness-floor map" in str(ds["reason"].sel(hypothesis="H3", fill=0.75).values[0, 0])


def test_a_hypothesis_is_counted_only_at_the_fills_it_is_defined_at(scored):
    from hcdamp.data.errors import InputError
    from hcdamp.validation.studies.representation import paper_setup

    _, ds, _ = scored
    wider = H.score_hypotheses(paper_setup(resolution_hz=2.0), [H.H0, H.H3], fills=(0.5, 0.75),
                               estimators=("linearised",))
    table = H.hypothesis_table(wider).sel(hypothesis="H3", target="exp")
    assert (table["missing"] == 4).all()  # 0.75 only (no map); 0.5 is outside H3's definition
    assert "scored only at fills 0.75" in str(wider["reason"].sel(hypothesis="H3", fill=0.5).values[0, 0])
    with pytest.raises(InputError, match="no hypothesis could be computed"):
        H.score_hypotheses(paper_setup(resolution_hz=2.0), [H.H3], fills=(0.5,))


def test_build_map_refuses_a_non_positive_modulus_scale():
    from hcdamp.data.errors import InputError
    from hcdamp.dem.coupling.surrogate import build_map

    with pytest.raises(InputError, match="modulus scale"):
        build_map(0.75, modulus_scale=0.0)


@pytest.fixture(scope="module")
def identified():
    from hcdamp.validation.studies.representation import paper_setup

    return H.score_hypotheses(paper_setup(resolution_hz=1.0), [H.H0, H.H2], fills=(0.75,),
                              estimators=("linearised", "half-power", "circle", "lscf"))


def test_each_value_carries_its_identification_spread(identified):
    """The spread (max - min of half-power, circle, LSCF) is each value's identification uncertainty: small for
    H2's nearly linear modes; none, with the reason, for H0's (3,1), whose band has no resonance peak."""
    from hcdamp.validation.studies.hypotheses_report import hypotheses_doc

    ds = identified
    h2 = ds.sel(hypothesis="H2", fill=0.75)
    assert (h2["identification_spread_relative"] < 0.25).all()
    z = h2["damping_ratio"].sel(estimator=["half-power", "circle", "lscf"]).values
    np.testing.assert_allclose(h2["identification_spread"].values, z.max(axis=1) - z.min(axis=1), rtol=1e-12)
    h0 = ds.sel(hypothesis="H0", fill=0.75, mode=int(np.flatnonzero(ds["label"].values == "(3,1)")[0]))
    assert np.isnan(float(h0["identification_spread"]))
    assert "a spread needs two" in str(h0["spread_reason"].values)
    doc = hypotheses_doc(ds, H.hypothesis_table(ds), [H.H0, H.H2])
    row = next(v for v in doc["values"] if v["hypothesis"] == "H0" and v["label"] == "(3,1)")
    assert row["identification_spread"] is None and "a spread needs two" in row["identification_spread_reason"]
