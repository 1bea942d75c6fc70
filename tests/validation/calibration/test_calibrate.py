"""``hcdamp calibrate``: the posterior recovers a known parameter, the loud failures, CAL.json round trip.

The physics tests generate "measurements" with the forward model itself at a known
parameter value (off the interpolation nodes) and check that the posterior recovers it;
the logic tests (choice by cross-validation, flat posterior, range warnings, schema) use a
cheap stand-in forward model with a known closed form.
"""

import json

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.validation.calibration import calfile, forward, parameters, posterior, run
from hcdamp.validation.cli import main

#: The synthetic campaign: two fills of Table 5 (the shipped maps), the paper's four modes.
FILLS = (0.5, 0.861)
#: The true acting mass fraction: between the nodes 0.096 and 0.21 of the default 6 (nearer the upper).
TRUE_FRACTION = 0.16


def _test_dict(fills, zetas, labels=("(1,1)", "(3,1)", "(1,3)", "(3,3)")):
    return {"source": "synthetic", "scene": None, "amplitude_g": None, "skipped": [],
            "configurations": [{"fill": f, "patches": None, "measured": dict(zip(labels, z))}
                               for f, z in zip(fills, zetas)]}


@pytest.fixture(scope="module")
def truth():
    """The forward model's damping (by the calibration's default estimator) at the true fraction, per fill."""
    t = _test_dict(FILLS, [[0.03] * 4] * len(FILLS))
    p = parameters.values(("acting_mass_fraction",), (TRUE_FRACTION,))
    out = []
    for c in t["configurations"]:
        r = forward.evaluate(forward.make_rig(run.configuration_scene(t, c)), p)
        out.append(np.exp(forward.observation(r, forward.ESTIMATORS[0])[0]))
    return np.array(out)


@pytest.fixture(scope="module")
def noise_free(truth):
    """Calibration of the acting mass fraction on the noise-free synthetic values."""
    return run.calibrate(_test_dict(FILLS, truth), ("acting_mass_fraction",))


@pytest.mark.slow
def test_map_factor_is_the_acting_mass(truth):
    """The map transform a (mu - i kappa) is exactly a particle mass a m_p: the same L1 as acting cells."""
    from hcdamp.dem.coupling.surrogate import load_map
    from hcdamp.validation.studies.representation import l1_modes, paper_setup

    setup = paper_setup(resolution_hz=1.0)
    m = load_map(0.75)
    by_cells = l1_modes(setup, m, 2400 * TRUE_FRACTION, 0.5)["damping_ratio"].values
    by_map = l1_modes(setup, parameters.parameterised_map(m, TRUE_FRACTION), 2400, 0.5)["damping_ratio"].values
    np.testing.assert_allclose(by_map, by_cells, rtol=1e-6)
    # and the dissipation scale changes the damping in the direction of kappa
    more = l1_modes(setup, parameters.parameterised_map(m, TRUE_FRACTION, 2.0), 2400, 0.5)["damping_ratio"].values
    assert np.all(more > by_cells)


def test_noise_free_posterior_recovers_the_fraction(noise_free):
    """Noise-free data from the forward model itself: the median within 10%, the truth inside the 90% interval.

    Not exact: the identification s.d. is part of the likelihood and depends on the parameter
    (the estimators agree better at smaller fractions), which pulls a noise-free posterior
    toward smaller values - 7% at this truth (0.149 for 0.16) with the protocol's half-power.
    """
    (p,) = noise_free["parameters"]
    assert p["median"] == pytest.approx(TRUE_FRACTION, rel=0.10)
    assert p["interval_90"][0] <= TRUE_FRACTION <= p["interval_90"][1]
    assert p["constrained"]
    # held-out fills predicted from the other one: the model is exact, so small errors
    assert noise_free["candidates"][0]["cv"]["mean_abs_error"] < 0.05


@pytest.mark.slow
def test_noisy_posterior_covers_the_truth(truth, rng_seed):
    """5% log-normal scatter: the truth lies within 3 posterior s.d. (fails ~0.3% of seeds, not 10%)."""
    rng = np.random.default_rng(rng_seed(16))
    noisy = truth * np.exp(0.05 * rng.standard_normal(truth.shape))
    cal = run.calibrate(_test_dict(FILLS, noisy), ("acting_mass_fraction",))
    (p,) = cal["parameters"]
    lo, hi = np.log(p["interval_90"])
    sd = (hi - lo) / (2 * 1.645)
    assert abs(np.log(p["median"]) - np.log(TRUE_FRACTION)) < 3 * sd
    assert sd < 0.3  # and it is informative (the bounds span ln 50 = 3.9)


def test_simulate_with_calibration_round_trip(noise_free, tmp_path, capsys):
    """calibrate -> CAL.json -> hcdamp simulate --calibration: calibrated median, interval, a-priori kept."""
    cal_path = tmp_path / "cal.json"
    calfile.write_calibration(noise_free, cal_path)
    assert main(["simulate", "--fidelity", "L1", "--fill", "0.75", "--json", "--calibration", str(cal_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["calibration"]["chosen"] == "acting_mass_fraction"
    for m in out["modes"]:
        lo, hi = m["damping_ratio_interval"]
        assert lo < m["damping_ratio"] < hi
        assert m["damping_ratio_a_priori"] > 0
    z = {m["label"]: m["damping_ratio"] for m in out["modes"]}
    # a fraction of ~0.2 at 75% fill: L1 damps (1,1) far less than the all-cells a-priori model
    prior = {m["label"]: m["damping_ratio_a_priori"] for m in out["modes"]}
    assert z["(1,1)"] < 0.5 * prior["(1,1)"]


@pytest.mark.slow
def test_prediction_outside_the_calibrated_range_warns(noise_free):
    from hcdamp.dem.coupling.scene import load_scene
    from dataclasses import replace

    scene = load_scene()
    scene = replace(scene, excitation=replace(scene.excitation, amplitude_g=1.0))
    with pytest.warns(RuntimeWarning, match="outside the calibrated amplitudes"):
        run.predict(noise_free, scene)
    with pytest.warns(RuntimeWarning, match="outside the calibrated fills"):
        run.predict(noise_free, run.configuration_scene(_test_dict([1.0], [[0.03] * 4]),
                                                         {"fill": 1.0, "patches": None}))


# ------------------------------------------------------------------------------------------------
# Logic on a stand-in forward model (closed form, no L1)
def test_observation_falls_back_in_order_and_spreads_over_the_estimators():
    """Chosen value where it exists, else the next estimator's; s.d. half the log range, or the fallback s.d."""
    result = {"half-power": np.array([0.02, np.nan, np.nan, 0.03]),
              "half-power-peak": np.array([0.025, 0.04, np.nan, np.nan]),
              "linearised": np.array([0.016, 0.05, 0.01, np.nan])}
    log_zeta, sd, fallback = forward.observation(result, "half-power")
    np.testing.assert_allclose(log_zeta[[0, 1, 2, 3]], np.log([0.02, 0.04, 0.01, 0.03]))
    np.testing.assert_array_equal(fallback, [False, True, True, False])
    assert sd[0] == pytest.approx(0.5 * np.log(0.025 / 0.016))  # the range of three, not a pair's
    np.testing.assert_allclose(sd[1:], forward.FALLBACK_IDENT_SD)  # fell back, or the only number
    assert np.isnan(forward.observation({e: np.full(1, np.nan) for e in forward.ESTIMATORS}, "linearised")[0][0])


# ------------------------------------------------------------------------------------------------

class _Rig:
    def __init__(self, fill):
        self.fill = fill


def _fake_evaluate(rig, params):
    """zeta = 0.01 (1 + fill) b^0.5 per mode: depends on the free mass fraction b only."""
    z = 0.01 * (1 + rig.fill) * params["free_mass_fraction"] ** 0.5 * np.array([1.0, 0.8, 0.6, 0.5])
    return {"labels": ["(1,1)", "(3,1)", "(1,3)", "(3,3)"], "frequency_hz": np.array([160.0, 550.0, 590.0, 900.0]),
            "linearised": z * 1.02, "half-power-peak": z * 0.98, "half-power": z}


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(forward, "make_rig", lambda scene, *a: _Rig(scene.patches[0].fill))
    monkeypatch.setattr(forward, "evaluate", _fake_evaluate)
    fills = (0.5, 0.75, 0.861)
    zetas = [_fake_evaluate(_Rig(f), parameters.values(("free_mass_fraction",), (0.3,)))["half-power"]
             for f in fills]
    return _test_dict(fills, zetas)


def test_candidates_are_chosen_by_cross_validation(fake):
    with pytest.warns(RuntimeWarning, match="not constrained"):
        cal = run.calibrate(fake, ("drive_factor",))
    (p,) = cal["parameters"]
    assert not p["constrained"] and p["interval_share_of_bounds"] > run.UNCONSTRAINED_SHARE
    cal = run.calibrate(fake, pairs=True)
    assert {c["name"] for c in cal["candidates"]} == {"+".join(c) for c in parameters.candidates(pairs=True)}
    assert len(cal["candidates"]) == 6  # three alone, three pairs; acting_mass_fraction only when named
    assert cal["chosen"]["name"] == "free_mass_fraction"  # exact model, fewest parameters among the tied
    assert cal["parameters"][0]["median"] == pytest.approx(0.3, rel=0.02)
    for c in cal["candidates"]:
        assert len(c["cv"]["folds"]) == 3
    # the whole procedure cross-validated: the exact model is chosen without each fill, and predicts it
    nested = cal["selection_cv"]
    assert [f["chosen"] for f in nested["folds"]] == ["free_mass_fraction"] * 3
    assert nested["mean_abs_error"] < 0.02 and nested["coverage_90"] == 1.0


def test_the_choice_is_cross_validated_too():
    """Nested CV: each fold's candidate is the one the other folds choose, scored on the held-out fold.

    Two stand-in candidates on three configurations of one value each: A predicts the first two
    exactly and the third 50% high, B predicts all 20% low.  Without the third, A is chosen
    (inner error 0 against 20%), so the third's nested error is A's 50%; without the first or
    the second, B's inner error (20%) beats A's (25% on average), so those folds score B (20%).
    """
    y = np.log([1.0, 1.0, 1.0])
    where = [(0, 0), (1, 0), (2, 0)]

    def fit(name, pred):
        mu = np.log(np.array([pred]))  # one grid point, one sigma: the posterior is that point
        sd = np.zeros_like(mu)
        folds = [{"error": [pred[i] - 1.0], "mean_abs_error": abs(pred[i] - 1.0), "covered": [True],
                  "coverage_90": 1.0} for i in range(3)]
        return {"name": name, "parameters": [name], "cv": {"folds": folds}, "_state": (None, None, mu, sd)}

    nested = run.selection_cv([fit("A", [1.0, 1.0, 1.5]), fit("B", [0.8, 0.8, 0.8])], y, where, [0.5, 0.75, 0.861])
    assert [f["chosen"] for f in nested["folds"]] == ["B", "B", "A"]
    assert nested["mean_abs_error"] == pytest.approx((0.2 + 0.2 + 0.5) / 3, rel=0.02)


def test_isolated_fallback_nodes_are_repaired_runs_are_kept():
    x = [np.log([0.1, 0.2, 0.4, 0.8, 1.0, 2.0])]
    table = np.array([1.0, 2.0, 9.0, 4.0, 7.0, 8.0])[:, None]
    flagged = np.array([False, False, True, False, True, True])[:, None]
    out = run.repair_isolated(table, flagged, x)
    assert out[2, 0] == pytest.approx(3.0)  # midway in log between 0.2 and 0.8: (2 + 4) / 2
    np.testing.assert_array_equal(out[[0, 1, 3, 4, 5], 0], table[[0, 1, 3, 4, 5], 0])  # a run stays


def test_free_mass_fraction_conserves_the_particle_mass():
    """b (mu - i kappa) + (1 - b): where the bed moves with its cell (mu 1, kappa 0) nothing changes."""
    from hcdamp.dem.coupling.surrogate import load_map

    m = load_map(0.75)
    out = parameters.parameterised_map(m, free_mass_fraction=0.4)
    np.testing.assert_allclose(out["mass_ratio"], 0.4 * m["mass_ratio"] + 0.6)
    np.testing.assert_allclose(out["damping_ratio"], 0.4 * m["damping_ratio"])
    low = m["accel"] < 0.8  # below lift-off at the low frequencies the bed is rigid mass
    np.testing.assert_allclose(out["mass_ratio"].where(low & (m["frequency"] < 300)).dropna("accel", how="all"),
                               m["mass_ratio"].where(low & (m["frequency"] < 300)).dropna("accel", how="all"),
                               rtol=0.03)
    with pytest.raises(InputError, match="two readings of one fact"):
        parameters.parse_parameters("free_mass_fraction,acting_mass_fraction")


def test_fewer_data_than_parameters_is_refused(tmp_path, capsys):
    f = tmp_path / "one.toml"
    f.write_text('modes = ["(1,1)"]\n[[row]]\nfill_fraction = 0.75\nexp = [0.04]\n')
    assert main(["calibrate", "--test", str(f), "--parameters", "acting_mass_fraction,drive_factor",
                 "-o", str(tmp_path / "cal.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1 measured value(s) cannot calibrate 2 parameters" in err[0]
    assert not (tmp_path / "cal.json").exists()


def test_bad_test_file_is_one_line(tmp_path, capsys):
    f = tmp_path / "bad.json"
    f.write_text('{"modes": ["(1,1)"], "row": [{"fill_fraction": 0.5, "exp": [1.5]}]}')
    assert main(["calibrate", "--test", str(f), "-o", str(tmp_path / "cal.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(f) in err[0] and "(0, 1)" in err[0]


@pytest.mark.parametrize("edit, why", [
    (lambda c: c.update(schema="other"), "schema"),
    (lambda c: c["prediction"]["points"][0].update(weight=5.0), "sum to"),
    (lambda c: c["chosen"].update(parameters=["nonsense"]), "chosen parameters"),
    (lambda c: c.pop("calibrated_on"), "calibrated_on"),
])
def test_bad_calibration_file_is_refused_before_the_run(fake, tmp_path, capsys, edit, why):
    cal = run.calibrate(fake, ("free_mass_fraction",))
    path = tmp_path / "cal.json"
    calfile.write_calibration(cal, path)
    assert calfile.read_calibration(path)["chosen"]["name"] == "free_mass_fraction"
    edit(cal)
    path.write_text(json.dumps(cal))
    assert main(["simulate", "--fidelity", "L1", "--json", "--calibration", str(path)]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and why in err[0] and cap.out == ""


def test_calibration_needs_l1(tmp_path, capsys):
    assert main(["simulate", "--fidelity", "L0", "--calibration", str(tmp_path / "x.json")]) == 2
    assert "applies to --fidelity L1" in capsys.readouterr().err


def test_predictive_quantiles_of_one_normal():
    """One component: the 5/50/95% quantiles are mu + (-1.645, 0, 1.645) sqrt(sigma^2 + s^2)."""
    w = np.zeros((1, 3))
    w[0, 1] = 1.0
    q = posterior.predictive_quantiles(w, np.array([[0.2]]), np.array([[0.3]]), np.array([0.1, 0.4, 0.9]))
    np.testing.assert_allclose(q[0], 0.2 + np.array([-1.6449, 0, 1.6449]) * 0.5, atol=2e-3)


def test_nodes_hold_the_neutral_value_and_the_bounds():
    for name, p in parameters.PARAMETERS.items():
        n = parameters.nodes(name, run.N_NODES)
        assert n.size == run.N_NODES and np.isclose(n, 1.0).any()
        assert n[0] == pytest.approx(p.lo) and n[-1] == pytest.approx(p.hi)


def test_choices_match_the_calibration():
    from hcdamp.validation import choices

    assert choices.CALIBRATION_ESTIMATORS == forward.ESTIMATORS


def test_a_prediction_read_by_a_stand_in_estimator_says_so(fake, monkeypatch):
    """Where the calibration's estimator gives no number, another stands in: the mode says so and it warns."""
    cal = run.calibrate(fake, ("free_mass_fraction",))

    def no_half_power_for_31(rig, params):
        r = _fake_evaluate(rig, params)
        r["half-power"] = np.where(np.arange(4) == 1, np.nan, r["half-power"])
        return r

    monkeypatch.setattr(forward, "evaluate", no_half_power_for_31)
    with pytest.warns(RuntimeWarning, match="stood in"):
        pred = run.predict(cal, run.configuration_scene(fake, fake["configurations"][1]))
    k = len(cal["prediction"]["points"])  # representative points (systematic resampling merges repeats)
    assert f"at {k} of {k} posterior points" in pred["(3,1)"]["estimator_fallback"]
    assert pred["(3,1)"]["damping_ratio"] is not None and "estimator_fallback" not in pred["(1,1)"]
