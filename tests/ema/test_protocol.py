"""The one identification protocol (ema.protocol): band per mode, pole selection, spread, on known answers."""

import numpy as np
import pytest

from hcdamp.ema import protocol as P
from hcdamp.ema import synth


@pytest.fixture(scope="module")
def analytic():
    """Noise-free analytic transmissibilities of the paper's four excited modes at its 13 sensors, 0.25 Hz lines."""
    modes = synth.default_modes(weak=False)
    frf = synth.transmissibility(modes, np.arange(100.0, 1000.0 + 1e-9, 0.25)).to_dataset()
    return modes, frf


def test_every_estimator_returns_the_known_damping_and_the_spread_is_small(analytic):
    """Linear, well separated modes: half-power, circle and LSCF within 1% of the true zeta (measured: <= 0.3%),
    starting from expected frequencies 1% off (a model's resonances are never exact)."""
    modes, frf = analytic
    ds = P.identify_expected(frf, 1.01 * modes["frequency"].values, modes["label"].values)
    zeta = modes["damping_ratio"].values
    assert (ds["reason"] == "").all()
    np.testing.assert_allclose(ds["damping_ratio"].values, np.broadcast_to(zeta[:, None], (4, 3)), rtol=0.01)
    np.testing.assert_allclose(ds["frequency"].values, np.broadcast_to(modes["frequency"].values[:, None], (4, 3)),
                               rtol=1e-3)
    assert (ds["identification_spread_relative"] < 0.01).all()
    spread = ds["damping_ratio"].max("estimator") - ds["damping_ratio"].min("estimator")
    np.testing.assert_allclose(ds["identification_spread"].values, spread.values, rtol=1e-12)
    # each band holds its own mode only: the edges lie between neighbouring modes
    f = modes["frequency"].values
    assert np.all((ds["band"].values[:, 0] < f) & (f < ds["band"].values[:, 1]))


def test_an_expected_mode_with_no_resonance_in_its_band_is_no_number_with_its_reason(analytic):
    """300 Hz: its band (221-407 Hz, between the 162.7 and 541.4 Hz modes) holds no mode.  The SDOF methods
    find no peak; LSCF's looser fallback gives a pole (365 Hz, zeta 0.009) whose interval reaches zero."""
    _, frf = analytic
    ds = P.identify_expected(frf, [162.7, 300.0], ["(1,1)", "none"])
    row = ds.isel(mode=1)
    for e in ("half-power", "circle", "lscf"):
        z, why = float(row["damping_ratio"].sel(estimator=e)), str(row["reason"].sel(estimator=e).values)
        assert np.isnan(z) and why, (e, z, why)
    assert "reaches zero" in str(row["reason"].sel(estimator="lscf").values)
    assert np.isnan(row["identification_spread"]) and "needs two" in str(row["spread_reason"].values)
    assert (ds["reason"].isel(mode=0) == "").all()  # the real mode beside it is unaffected


def test_a_spread_needs_two_finite_values():
    d, rel, why = P.spread([0.02, np.nan, np.nan])
    assert np.isnan(d) and np.isnan(rel) and "needs two" in why
    d, rel, why = P.spread([0.01, 0.03, 0.02])
    assert d == pytest.approx(0.02) and rel == pytest.approx(1.0) and why == ""


def test_without_expected_modes_the_protocol_is_modal_identify(analytic):
    """hcdamp modal's default: ema.modal.identify on the band, every mode reported (the same call)."""
    from hcdamp.ema.modal import identify

    _, frf = analytic
    a, b = P.identify_band(frf, "lscf", (120.0, 1000.0)), identify(frf, "lscf", (120.0, 1000.0))
    np.testing.assert_array_equal(a["damping_ratio"].values, b["damping_ratio"].values)


def test_bad_expected_modes_are_refused(analytic):
    from hcdamp.data.errors import InputError

    _, frf = analytic
    with pytest.raises(InputError, match="positive and finite"):
        P.identify_expected(frf, [0.0, 500.0])
    with pytest.raises(InputError, match="unknown method"):
        P.identify_expected(frf, [500.0], methods=("peak",))


def _found(freqs, zetas):
    import xarray as xr

    return xr.Dataset({"frequency": ("mode", np.asarray(freqs, float)),
                       "damping_ratio": ("mode", np.asarray(zetas, float))})


def test_a_resonance_split_in_two_is_warned_not_silent():
    """Two identified modes sharing one half-power band (a circle fit once split one resonance into
    modes 1 Hz apart and reported zeta 0.065 where half-power and LSCF gave 0.017): the one reported
    carries a warning naming the other; well-separated modes carry none."""
    split = P.split_warning(_found([600.0, 601.0, 700.0], [0.017, 0.065, 0.01]), 0, (550.0, 650.0))
    assert "601.0 Hz" in split and "at risk" in split and "700.0" not in split  # 700 Hz is outside the band
    # half-power bands 600 +- 6 Hz and 612 +- 6.1 Hz: they just do not overlap
    assert P.split_warning(_found([600.0, 612.2], [0.01, 0.01]), 0, (550.0, 650.0)) == ""
    assert P.split_warning(_found([600.0, 611.8], [0.01, 0.01]), 0, (550.0, 650.0)) != ""
    assert P.split_warning(_found([600.0, np.nan], [0.01, np.nan]), 0, (550.0, 650.0)) == ""


def test_no_split_warning_on_well_separated_modes(analytic):
    """The paper's four modes, noise free: no estimator's value is flagged (no false alarm) and the
    JSON record carries no warning entry."""
    modes, frf = analytic
    ds = P.identify_expected(frf, 1.01 * modes["frequency"].values, modes["label"].values)
    assert all("half-power band" not in str(w) for w in ds["warning"].values.ravel())
    assert all("half-power band" not in w for k in range(4)
               for w in P.mode_record(ds, k)["damping_by_estimator_warning"].values())


def test_a_mode_far_from_the_expected_one_is_not_taken_for_it(analytic):
    """Expected at 420 Hz, its band (261-675 Hz) holds only the 541.4 Hz mode, 29% away: no number, with the
    reason, for every estimator - not the other mode's damping reported as the expected one's.  Seen on
    two patches, one off-centre: an unexpected mode at 288 Hz was reported as (3,1), expected at 475 Hz."""
    _, frf = analytic
    ds = P.identify_expected(frf, [162.7, 420.0], ["(1,1)", "(3,1)?"])
    row = ds.isel(mode=1)
    for e in ("half-power", "circle", "lscf"):
        z, why = float(row["damping_ratio"].sel(estimator=e)), str(row["reason"].sel(estimator=e).values)
        assert np.isnan(z) and "from the expected" in why, (e, z, why)
    assert (ds["reason"].isel(mode=0) == "").all()
    # a model's resonance a few % off the test's is still matched (within FREQUENCY_TOLERANCE)
    near = P.identify_expected(frf, [162.7, 541.4 * 1.08], ["(1,1)", "(3,1)"])
    assert (near["reason"] == "").all()
