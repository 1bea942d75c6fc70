"""Trade-off studies on small grids: Pareto fronts, the physics of each map, files written."""

import json

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.validation.cli import main
from hcdamp.validation.report.figures import pareto_front
from hcdamp.validation.studies.expansion_tradeoff import expansion_tradeoff
from hcdamp.validation.studies.simulator_tradeoff import (MODE1_LINES_HZ, l2_case, l2_tradeoff, mode1_scene, sdof_fit,
                                                   simulator_tradeoff, simulator_tradeoff_runs,
                                                   stepped_transmissibility)


def _non_dominated(cost, error, front):
    """Check `front` (bool) is exactly the set of finite points no other point dominates."""
    cost, error = np.asarray(cost, float), np.asarray(error, float)
    for i in range(cost.size):
        dominated = np.any((cost <= cost[i]) & (error <= error[i]) & ((cost < cost[i]) | (error < error[i])))
        assert bool(front[i]) == (not dominated and np.isfinite(error[i])), i


def test_pareto_front_by_brute_force(rng_seed):
    rng = np.random.default_rng(rng_seed(1))
    cost, err = rng.random(40), rng.random(40)
    err[3] = np.nan
    front = np.zeros(40, bool)
    front[pareto_front(cost, err)] = True
    _non_dominated(cost, err, front)


@pytest.fixture(scope="module")
def expansion(rng_seed):
    return expansion_tradeoff(n_modes=4, repeats=1, seed=rng_seed(0))


def test_expansion_tradeoff_physics(expansion):
    ds = expansion
    err = ds["mac_error"]
    # Static expansion neglects inertia: it is the least accurate and warns on the modes above
    # half the first pinned frequency; SEREP on the model's own modes is the most accurate.
    assert float(err.sel({"method": "static"})) == float(err.max())
    assert int(ds["warnings"].sel({"method": "static"})) > 0
    assert float(err.sel({"method": "serep"})) == float(err.min()) and float(err.sel({"method": "serep"})) < 1e-3
    # EMS at 2% frequency error and 2% noise, far from the pinned spectrum: MAC > 0.99 on every mode.
    assert float(ds["min_mac"].sel({"method": "ems"})) > 0.99
    assert str(ds["used"].sel({"method": "auto"}).item()) in ("ems", "ems,serep", "serep")
    _non_dominated(ds["cpu_s"].values, err.values, ds["pareto"].values)


def test_simulator_tradeoff_levels_and_knobs():
    ds = simulator_tradeoff(n_sides=(2, 4), resolutions=(1.0,), repeats=1, l2=None)
    level = ds["level"].values
    l0, l1 = np.flatnonzero(level == "L0"), np.flatnonzero(level == "L1")
    assert l0.size == 1 and l1.size == 2
    # L0: the particles dissipate nothing, so its damping is the bare plate's (Table 3): below the
    # experiment for every excited mode.  L1 adds the particles' dissipation: above L0 on every mode.
    assert np.all(ds["damping"].values[l0[0]] < ds["exp"].values)
    assert np.all(ds["damping"].values[l1] > ds["damping"].values[l0[0]])
    # Fewer representative points change L1's damping by a few percent (discretisation), not 2x.
    coarse = ds["error_vs_reference"].values[l1[0]]
    assert 1e-3 < coarse < 0.15 and ds["error_vs_reference"].values[l1[1]] == 0.0
    _non_dominated(ds["cpu_s"].values, ds["error_vs_exp"].values, ds["pareto"].values)


def test_tradeoff_cli_writes_json_and_png(tmp_path, capsys):
    argv = ["study", "tradeoff", "--part", "expansion", "simulator", "--quick", "--json", "-o", str(tmp_path)]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"expansion", "simulator"}
    for part in ("expansion", "simulator"):
        assert (tmp_path / f"tradeoff_{part}.png").stat().st_size > 10_000
        on_file = json.loads((tmp_path / f"tradeoff_{part}.json").read_text())
        assert on_file == doc[part] and any(c["pareto"] for c in on_file["cases"])
    assert {c["method"] for c in doc["expansion"]["cases"]} == {"auto", "ems", "serep", "static"}
    assert {c["level"] for c in doc["simulator"]["cases"]} == {"L0", "L1"}
    l2 = [r for r in doc["simulator"]["l2_runs"] if r["level"] == "L2"]
    assert len(l2) == 1 and l2[0]["n_rep"] == 1 and 0 < l2[0]["zeta"] < 0.5


def test_simulator_tradeoff_rejects_bad_knobs(tmp_path):
    with pytest.raises(InputError):
        simulator_tradeoff(n_sides=(0,))
    with pytest.raises(InputError):
        expansion_tradeoff(methods=("bogus",), repeats=1)


def test_sdof_fit_recovers_a_known_mode():
    f = np.asarray(MODE1_LINES_HZ)
    r = f / 158.3
    T = (0.4 + 3.1j) / (1 - r**2 + 2j * 0.087 * r) + (0.9 - 0.2j)
    fn, zeta, sigma, rms = sdof_fit(f, T, 160.0)
    assert fn == pytest.approx(158.3, rel=1e-6) and zeta == pytest.approx(0.087, rel=1e-5) and rms < 1e-6
    with pytest.raises(InputError):
        sdof_fit(f[:3], T[:3], 160.0)


def _sdof_recording(zeta, dwell_s, fn=160.0):
    """A stepped-sine virtual recording whose every sensor is a base-excited linear SDOF (fn, zeta)."""
    from scipy.signal import lsim

    from hcdamp.dem.coupling.excitation import base_acceleration
    from hcdamp.dem.coupling.virtual import virtual_recording

    scene = mode1_scene(1, 1.0, dwell_s)
    exc, fs = scene.excitation, scene.fs
    t = np.arange(int(round(exc.duration_s * fs))) / fs
    base = base_acceleration(exc, t, None, fs)
    wn = 2 * np.pi * fn
    y = lsim(([2 * zeta * wn, wn**2], [1, 2 * zeta * wn, wn**2]), base, t)[1]
    sensors = scene.sensor_table()
    rec = virtual_recording(np.tile(y, (sensors.sizes["channel"], 1)), base, sensors, fs, exc.describe())
    return rec, list(exc.frequencies_hz)


def test_stepped_transmissibility_of_a_linear_sdof():
    rec, lines = _sdof_recording(0.1, 0.08)
    T, unsteady = stepped_transmissibility(rec, lines)
    w, wn = 2 * np.pi * np.asarray(lines), 2 * np.pi * 160.0
    exact = (wn**2 + 2j * 0.1 * wn * w) / (wn**2 - w**2 + 2j * 0.1 * wn * w)
    assert np.abs(T / exact - 1).max() < 0.01 and np.abs(unsteady).max() < 0.02  # first dwell starts from rest
    # a lightly damped mode does not settle within a short dwell: loud, not silently wrong
    rec, lines = _sdof_recording(0.003, 0.04)
    with pytest.warns(RuntimeWarning, match="not steady"):
        stepped_transmissibility(rec, lines)
    with pytest.raises(InputError, match="too short"):
        stepped_transmissibility(rec.isel(time=slice(0, 200)), lines)


@pytest.fixture(scope="module")
def l2_runs(tmp_path_factory):
    cache = tmp_path_factory.mktemp("l2cases")
    return l2_tradeoff("quick", n_sides=(4,), cache_dir=cache), cache


def _levels(ds):
    level = ds["run_level"].values
    return (np.flatnonzero(level == lv) for lv in ("L0", "L1", "L2"))


def test_l2_tradeoff_physics(l2_runs):
    ds, _ = l2_runs
    zeta = ds["run_zeta"].values
    l0, l1, l2 = _levels(ds)
    assert l0.size == 1 and l1.size == 1 and l2.size == 1
    # L0 is linear: the one-mode fit recovers its (1,1) modal damping (Table 3) and frequency.
    assert zeta[l0[0]] == pytest.approx(0.0227, rel=0.01)
    assert ds["run_fn_hz"].values[l0[0]] == pytest.approx(138.2, rel=0.005)
    # The bed dissipates: L2 (one cell for all 2400) several times L0's damping, and near L1
    # (BENCHMARKS: within 3-5% at N_rep 16; one cell over-weights the centre by ~10% in phi^2).
    assert zeta[l2[0]] > 3 * zeta[l0[0]]
    assert abs(zeta[l2[0]] / zeta[l1[0]] - 1) < 0.25
    assert ds["run_error"].values[l2[0]] == 0.0  # the only L2 run is its own reference
    _non_dominated(ds["run_cpu_s"].values, ds["run_error"].values, ds["run_pareto"].values)
    # the second harmonic moves (1,1) little: 2f has no excited mode nearby (BENCHMARKS: -8.4% -> +2.7% vs L2)
    l1h = np.flatnonzero(ds["run_level"].values == "L1-2h")
    assert l1h.size == 1 and abs(zeta[l1h[0]] / zeta[l1[0]] - 1) < 0.15
    runs = simulator_tradeoff_runs(ds)
    assert [r["level"] for r in runs] == ["L0", "L1", "L1-2h", "L2"] and runs[0]["dt_s"] is None


def test_l2_case_is_read_back_from_its_cache(l2_runs):
    ds, cache = l2_runs
    import time

    t = time.process_time()
    again = l2_case(1, 1.0, 0.08, cache_dir=cache)
    assert time.process_time() - t < 1.0
    assert again["zeta"] == float(ds["run_zeta"].values[-1])


@pytest.mark.slow
def test_l2_reference_is_the_most_converged_run(tmp_path):
    ds = l2_tradeoff(((1, 1.0, 0.08), (2, 1.0, 0.08)), n_sides=(4,), cache_dir=tmp_path)
    _, _, l2 = _levels(ds)
    assert "N_rep 2" in ds.attrs["l2_reference"] and ds["run_error"].values[l2[1]] == 0.0
    # one cell vs two: the sampling of mode (1,1) (phi^2 10% vs 6% off the patch mean) moves zeta by < 15%
    assert 0 < ds["run_error"].values[l2[0]] < 0.15


def test_l2_knobs_refused_loudly():
    with pytest.raises(InputError):
        l2_tradeoff(((0, 1.0, 0.08),))
    with pytest.raises(InputError, match="unstable"):  # 2 us: beyond t_contact/10 at the scene's impact speed
        mode1_scene(16, 2.0, 0.08)
