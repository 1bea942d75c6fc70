"""Few sensors, more modes than they can separate: expansion must never return another mode silently.

Known-answer cases on the built-in plate (validation.studies.expansion_aliasing): truth "A" with core
shear G_xz +30 %, G_yz -15 %, densities +8 % and a soft patch; eight measured modes ((1,1), (3,1),
(1,3), (3,3), (2,1), (1,2), (2,2), (3,2)) at nine off-node sensors with 5 % noise.  Before the
per-mode SEREP basis and the aliasing checks, auto chose one shared SEREP basis of 4 modes nearest
to any measured frequency and returned other modes (MAC ~ 0) without a warning.
"""

import numpy as np
import pytest

from hcdamp.expansion import diagnostics as dg
from hcdamp.expansion.aliasing import identify, sensor_auto_mac
from hcdamp.expansion.correlate import mac
from hcdamp.expansion.expand import expand
from hcdamp.expansion.measured import measured_modes
from hcdamp.expansion.serep import auto_basis
from hcdamp.expansion.sensors import map_sensors

MAC_BROKEN = 0.9  # below this the result is not the mode: it must be warned


def _smap(model, xy):
    import xarray as xr

    sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(len(xy))], "x": ("channel", xy[:, 0]),
                              "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * len(xy))})
    return map_sensors(model.dofs, sens, outline=model.meta.get("outline_m"))


@pytest.fixture(scope="module")
def truth_a():
    from hcdamp.expansion.femodes import fe_modes
    from hcdamp.validation.studies.expansion_aliasing import MESH, TARGETS8, TRUTHS
    from hcdamp.validation.studies.expansion_stability import perturbed_truth

    nominal, truth, ft, St = perturbed_truth(MESH, targets=TARGETS8, count=16, **TRUTHS["A"])
    fe = fe_modes(nominal.fe, fmax_hz=2.0 * ft.max())
    return nominal, truth, ft, St, fe


def _case(truth_a, xy, seed):
    nominal, truth, ft, St, fe = truth_a
    L, W = nominal.props.length_m / 2, nominal.props.width_m / 2
    import xarray as xr

    sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(len(xy))], "x": ("channel", xy[:, 0]),
                              "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * len(xy))})
    sm = map_sensors(nominal.fe.dofs, sens, outline=(-L, L, -W, W))
    phi = np.asarray(sm.C @ St.T).T
    phi = phi + 0.05 * np.abs(phi).max(axis=1, keepdims=True) * np.random.default_rng(seed).standard_normal(phi.shape)
    return sm, measured_modes(ft, phi, sm.channels)


@pytest.mark.slow
@pytest.mark.parametrize("layout", ["default-9", "grid-9", "random-9-0"])
def test_auto_with_nine_sensors_and_eight_modes_is_not_silently_wrong(truth_a, layout, rng_seed):
    """The reported failure: auto's SEREP returned other modes (MAC ~ 0) with no warning."""
    from hcdamp.validation.studies.expansion_aliasing import small_layouts

    nominal, truth, ft, St, fe = truth_a
    sm, md = _case(truth_a, small_layouts(9, 1)[layout], seed=rng_seed(3))
    r = expand(nominal.fe, sm, md, method="auto", fe=fe)
    macs = np.diag(mac(r.shape.values, St, truth.fe.M))
    warned = np.array([bool(w) for w in r.warning.values])
    assert not np.any((macs < MAC_BROKEN) & ~warned), (layout, macs, r.method_used.values)
    used = r.method_used.values != "ems"
    assert used.any()  # the case does exercise the fallback (EMS is near a pinned frequency somewhere)
    # where SEREP was used it is the measured mode (known answer, 5 % noise + model error)
    assert macs[used].min() >= 0.95, (layout, macs, r.method_used.values)
    # and the recorded pairing is the mode's own FE mode (its frequency within 10 % of the truth's)
    assert np.all(np.abs(r.paired_fe_frequency.values[used] / ft[used] - 1) < 0.1)


@pytest.mark.slow
def test_diagonal_layout_aliases_and_every_method_says_so(truth_a, rng_seed):
    """Sensors on x/L = y/W: (m,n) and (n,m) coincide at every sensor.  SEREP must not be chosen
    silently for them; forced SEREP warns; every result below MAC 0.9 is warned, whatever the method."""
    from hcdamp.validation.studies.expansion_aliasing import TARGETS8, small_layouts

    nominal, truth, ft, St, fe = truth_a
    sm, md = _case(truth_a, small_layouts(9, 0)["diagonal-9"], seed=rng_seed(4))
    pairs = [TARGETS8.index(t) for t in ("(3,1)", "(1,3)", "(2,1)", "(1,2)")]
    results = {m: expand(nominal.fe, sm, md, method=m, fe=fe) for m in ("auto", "serep", "ems")}
    for name, r in results.items():
        macs = np.diag(mac(r.shape.values, St, truth.fe.M))
        warned = np.array([bool(w) for w in r.warning.values])
        assert not np.any((macs < MAC_BROKEN) & ~warned), (name, macs)
    serep = results["serep"]
    for i in pairs:
        assert serep.alias_mac.values[i] > 0.99
        assert "indistinguishable at the sensors" in serep.warning.values[i]
    auto = results["auto"]
    assert not any(auto.method_used.values[i] == "serep" for i in pairs)


def test_serep_basis_without_the_measured_mode_is_flagged(plate, scenario):
    """Forced SEREP on a basis that lacks the measured FE mode fits another mode: flagged, not silent."""
    fe = scenario["nominal_modes"]
    sm = _smap(plate, scenario["layouts"]["default"])
    md = measured_modes(fe.frequency.values[[6]], np.asarray(sm.C @ fe.shape.values[6])[None], sm.channels)
    bad = expand(plate, sm, md, method="serep", fe=fe, serep_basis=[0, 1, 2, 3, 4])
    assert mac(bad.shape.values[0], fe.shape.values[6], plate.M)[0, 0] < 0.5  # it is not the mode ...
    assert "paired FE mode" in bad.warning.values[0]  # ... and says so
    good = expand(plate, sm, md, method="serep", fe=fe, serep_basis=[4, 5, 6, 7])
    assert good.warning.values[0] == "" and good.paired_mac.values[0] > 1 - 1e-9
    assert good.paired_fe_frequency.values[0] == pytest.approx(fe.frequency.values[6], rel=1e-12)


def test_sensor_auto_mac_and_identification_known_answer():
    """Two FE modes equal at the sensors (auto-MAC 1): ambiguous inside the window, excluded outside it."""
    rng = np.random.default_rng(0)  # a fixed sensor matrix: the known answer is built into it, not drawn
    Phi_s = rng.standard_normal((6, 4))
    Phi_s[:, 2] = -2.0 * Phi_s[:, 0]  # mode 2 is mode 0 seen at the sensors (scaled, sign flipped)
    A = sensor_auto_mac(Phi_s)
    assert A[0, 2] == pytest.approx(1.0, abs=1e-12) and np.all(np.diag(A) == 0)
    assert A[0, 1] < dg.MAX_SENSOR_AUTOMAC
    meas = Phi_s[:, [0]].T
    near = identify(np.array([100.0, 150.0, 105.0, 300.0]), Phi_s, [100.0], meas, dg.MAX_SENSOR_AUTOMAC)
    assert near["ambiguous"][0] and near["aliased"][0] == [2] and near["alias_mac"][0] == pytest.approx(1.0)
    far = identify(np.array([100.0, 150.0, 400.0, 300.0]), Phi_s, [100.0], meas, dg.MAX_SENSOR_AUTOMAC)
    assert not far["ambiguous"][0] and far["paired"][0] == 0
    basis = auto_basis(np.array([100.0, 150.0, 400.0, 300.0]), Phi_s, [100.0], 10.0, 3, first=0,
                       exclude=far["aliased"][0], max_auto_mac=dg.MAX_SENSOR_AUTOMAC)
    assert 0 in basis and 2 not in basis


def test_regularised_result_of_another_mode_is_rejected(plate, scenario, monkeypatch):
    """Where the regularised expansion breaks: the measured frequency (489 Hz, the (2,2) FE mode's) is far
    from the measured shape's FE mode ((3,2), 721 Hz, outside the pairing window).  The minimum
    dynamic residual result follows the shape to the (3,2) mode; it is rejected, and auto keeps the warned
    EMS shape instead of returning it as the 489 Hz mode."""
    monkeypatch.setattr(dg, "ems_warning", lambda gain, gap: "EMS cannot be trusted: test.")
    monkeypatch.setattr(dg, "serep_warning", lambda cond, k, m: "SEREP cannot be trusted: test.")
    fe = scenario["nominal_modes"]
    sm = _smap(plate, scenario["layouts"]["default"])
    md = measured_modes(fe.frequency.values[[3]], np.asarray(sm.C @ fe.shape.values[6])[None], sm.channels)
    r = expand(plate, sm, md, method="auto", fe=fe, noise=0.5)
    assert r.method_used.values[0] == "ems"
    assert "regularised result was rejected" in r.warning.values[0]
    assert f"looks like the FE mode at {fe.frequency.values[6]:.1f} Hz" in r.warning.values[0]
    assert r.paired_fe_frequency.values[0] == pytest.approx(fe.frequency.values[3], rel=1e-12)


# --- The aliasing study (tests/bench/bench_expansion_aliasing.py --write tests/expansion/data) ---

DATA = __import__("pathlib").Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def study():
    import pandas as pd
    import xarray as xr

    from hcdamp.validation.studies.expansion_aliasing import derive_aliasing_thresholds

    cases = xr.Dataset.from_dataframe(pd.read_csv(DATA / "aliasing_cases.csv", index_col="case"))
    bases = xr.Dataset.from_dataframe(pd.read_csv(DATA / "aliasing_bases.csv", index_col="basis"))
    return cases, bases, derive_aliasing_thresholds(cases, bases)


def test_aliasing_study_covers_few_sensors_many_modes(study):
    from hcdamp.validation.studies.expansion_aliasing import FAMILIES, TARGETS8

    cases, bases, d = study
    assert set(cases["family"].values) == set(FAMILIES)
    assert set(cases["n_sensors"].values) == {7, 9, 11}
    assert set(cases["truth"].values) == {"A", "B"} and set(cases["target"].values) == set(TARGETS8)
    # the study holds the reported failure: the earlier shared-basis SEREP, chosen wherever EMS warned,
    # returned another mode (MAC < 0.9) in many cases, silently
    assert d["naive_wrong"] >= 20
    # and places where every method breaks (the diagonal layouts), which must all be warned
    assert d["ems"]["broken"] >= 10 and d["auto"]["broken"] >= 5


def test_no_method_is_silently_wrong_on_any_layout_family(study):
    cases, _, d = study
    for method in ("auto", "ems", "serep"):
        assert d[method]["missed"] == 0, (method, d[method])
    # auto is right wherever it does not warn, and better than forced EMS
    assert d["auto"]["min_mac_unwarned"] >= MAC_BROKEN
    assert d["auto"]["broken"] <= d["ems"]["broken"]


def test_aliasing_thresholds_from_the_study(study):
    cases, bases, d = study
    # every pairing by sensor MAC that failed had an aliased partner above the threshold in the window:
    # the ambiguity is always flagged
    assert d["n_misidentified"] >= 1 and d["misid_alias_min"] > dg.MAX_SENSOR_AUTOMAC
    amb = cases["ambiguous"].values.astype(bool)
    assert np.all(amb[~cases["paired_ok"].values.astype(bool)])
    # the shape check fires on no forced SEREP result that was right
    assert d["serep_good_paired_min"] >= dg.MIN_PAIRED_MAC


@pytest.mark.slow
def test_aliasing_study_reproduces_the_committed_rows(study):
    """Re-run one layout of the study (truth A, grid-7) and compare with the committed table."""
    from hcdamp.validation.studies.expansion_aliasing import aliasing_study, study_layouts

    cases, bases, _ = study
    layouts = study_layouts()
    k = list(layouts).index("grid-7")
    # the study seeds the noise by the layout's position: run it at the same position
    subset = {name: xy for i, (name, xy) in enumerate(layouts.items()) if i <= k}
    new, _ = aliasing_study(subset, truths=("A",), basis_draws=0)
    new = new.where(new["layout"] == "grid-7", drop=True)
    old = cases.where((cases["layout"] == "grid-7") & (cases["truth"] == "A"), drop=True)
    for v in ("auto_mac", "ems_mac", "serep_mac", "naive_mac", "alias_near"):
        np.testing.assert_allclose(new[v].values, old[v].values, rtol=1e-4, atol=1e-5, err_msg=v)
    assert list(new["auto_method"].values) == list(old["auto_method"].values)


def test_thirteen_sensor_thresholds_hold_on_the_combined_study(study):
    """MIN_PINNED_GAP, MAX_NOISE_GAIN and MAX_SEREP_CONDITION (from 13 sensors, 2 % noise) re-checked
    with 7-11 sensors, 5 % noise and the larger model error."""
    cases, bases, d = study
    # every broken EMS (MAC < 0.9) lies within the gap threshold: the gap alone flags it ...
    assert d["gap_broken_max"] < dg.MIN_PINNED_GAP and np.isinf(d["gain_outside_broken_min"])
    # ... but degraded ones (0.92 <= MAC < 0.97) now occur outside it: not broken, so not warned
    assert d["ems_outside_min_mac"] >= MAC_BROKEN
    # SEREP: the bases SEREP builds stay within the condition limit, and the limit is where the random
    # bases degrade: >= 90 % good within it, < 75 % in the next factor of two (a few poor ones occur from
    # cond_2 ~ 1 on: a basis lacking the modes the model error mixes in, not conditioning)
    assert d["serep_cond_max"] <= dg.MAX_SEREP_CONDITION
    assert d["cond_good_rate_within"] >= 0.9 and d["cond_good_rate_above"] < 0.75
