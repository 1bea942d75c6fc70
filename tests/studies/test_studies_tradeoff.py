"""Trade-off studies on small grids: Pareto fronts, the physics of each map, files written."""

import json

import numpy as np
import pytest

from validation.cli import main
from validation.report.figures import pareto_front
from validation.studies.expansion_tradeoff import expansion_tradeoff
from validation.studies.simulator_tradeoff import simulator_tradeoff


def _non_dominated(cost, error, front):
    """Check `front` (bool) is exactly the set of finite points no other point dominates."""
    cost, error = np.asarray(cost, float), np.asarray(error, float)
    for i in range(cost.size):
        dominated = np.any((cost <= cost[i]) & (error <= error[i]) & ((cost < cost[i]) | (error < error[i])))
        assert bool(front[i]) == (not dominated and np.isfinite(error[i])), i


def test_pareto_front_by_brute_force():
    rng = np.random.default_rng(1)
    cost, err = rng.random(40), rng.random(40)
    err[3] = np.nan
    front = np.zeros(40, bool)
    front[pareto_front(cost, err)] = True
    _non_dominated(cost, err, front)


@pytest.fixture(scope="module")
def expansion():
    return expansion_tradeoff(n_modes=4, repeats=1)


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
    ds = simulator_tradeoff(n_sides=(2, 4), resolutions=(1.0,), repeats=1)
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


def test_simulator_tradeoff_rejects_bad_knobs(tmp_path):
    from data.errors import InputError

    with pytest.raises(InputError):
        simulator_tradeoff(n_sides=(0,))
    with pytest.raises(InputError):
        expansion_tradeoff(methods=("bogus",), repeats=1)
