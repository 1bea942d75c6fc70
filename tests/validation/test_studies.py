"""Studies on small grids: reproduce Table 4/5, the EMA speed-vs-accuracy trade-off."""

import json

import numpy as np
import pytest

from hcdamp.data import load_bare_modes
from hcdamp.data.errors import InputError
from hcdamp.validation.cli import main
from hcdamp.validation.studies.reproduce import table4, table5
from hcdamp.validation.studies.stability import resolution_map
from hcdamp.validation.pipeline import damping_error
from hcdamp.validation.studies.tradeoff import ema_tradeoff


def test_table4_pairs_by_label_within_the_papers_accuracy():
    ds = table4()
    # The paper's ANSYS shell model and our MITC4 sandwich plate (56x52) are different models of
    # Table 1: every paired mode agrees within 2%; (1,1) is docs/theory.md's 165.6 Hz within 0.5%.
    err = ds["error_vs_ansys_percent"].values
    assert np.all(np.isfinite(err)) and np.all(np.abs(err) < 2.0)
    assert float(ds["ours"].sel(mode=1)) == pytest.approx(165.6, rel=5e-3)
    # Our (1,4) mode has no ANSYS counterpart (docs/theory.md): it must be reported as unpaired.
    assert "(1,4)" in [str(u) for u in ds.attrs["unpaired"]]


def test_table5_bare_row_is_table3_and_particles_add_damping_to_mode_1():
    ds = table5(fills=[0.0, 0.75])
    bare = load_bare_modes()
    np.testing.assert_allclose(ds["ours"].sel(fill_fraction=0.0).values, bare["damping_ratio"].values)
    np.testing.assert_allclose(ds["exp"].sel(fill_fraction=0.75).values, [0.0426, 0.0241, 0.0212, 0.0178])
    if "no describing-function map" in str(ds["note"].sel(fill_fraction=0.75).item()):
        pytest.skip("no L1 map for 75% fill in this checkout")
    # The paper's central observation: the centre patch raises the (1,1) damping above the bare plate's.
    assert float(ds["ours"].sel(fill_fraction=0.75, mode=1)) > bare["damping_ratio"].values[0]
    err = ds["error_vs_exp_percent"].sel(fill_fraction=0.75).values
    ours, exp = ds["ours"].sel(fill_fraction=0.75).values, ds["exp"].sel(fill_fraction=0.75).values
    np.testing.assert_allclose(err, 100 * (ours - exp) / exp)


def test_table5_rejects_percent_fills(capsys):
    with pytest.raises(InputError, match="fractions"):
        table5(fills=[75.0])
    assert main(["reproduce", "table5", "--fill", "75"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "0.75, not 75" in err


def test_reproduce_table4_json(capsys):
    assert main(["reproduce", "table4", "--mesh", "28x26", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [m["label"] for m in doc["modes"]][:2] == ["(1,1)", "(2,1)"]


def test_damping_error_counts_a_missing_mode_as_total_error():
    import xarray as xr

    truth = xr.Dataset({"frequency": ("mode", [100.0, 200.0]), "damping_ratio": ("mode", [0.02, 0.01])})
    found = xr.Dataset({"frequency": ("mode", [100.5]), "damping_ratio": ("mode", [0.021])})
    err, n = damping_error(found, truth)
    assert n == 1 and err == pytest.approx((0.05 + 1.0) / 2)


@pytest.mark.slow
def test_ema_tradeoff_small_grid(tmp_path, rng_seed):
    ds = ema_tradeoff(resolutions=(1.0, 0.5), overlaps=(2 / 3,), methods=("lscf", "half-power"), duration_s=30.0,
                      seed=rng_seed(0))
    assert ds.sizes["case"] == 4
    assert np.all(ds["found"].values == 4)
    # Exact sweep, 2% noise, resolution-corrected estimators: every case within 2% in damping.
    assert np.all(ds["damping_error"].values < 0.02)
    assert ds["pareto"].values.any()
    assert main(["study", "tradeoff", "--part", "ema", "--resolution", "1", "--overlap", "0.667",
                 "--methods", "half-power", "--duration", "20", "-o", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "tradeoff_ema.json").read_text())
    assert len(doc["cases"]) == 1 and (tmp_path / "tradeoff_ema.png").stat().st_size > 10_000


def test_resolution_warning_thresholds_against_the_map(tmp_path, capsys):
    """ema.modal.RESOLUTION against the measured map: quiet and accurate below, warned above."""
    ds = resolution_map(ratios=(0.2, 0.33, 1.0), noise=0.005)
    for j, m in enumerate(ds["method"].values):
        thr = float(ds["threshold"].values[j])
        err = ds["damping_error"].values[:, j]
        warned = ds["warned"].values[:, j]
        below = ds["ratio"].values < thr
        # Below its threshold a method is accurate to 1.5% and silent...
        assert np.all(np.abs(err[below]) < 0.015), (m, err)
        assert not warned[below].any(), m
        # ... and at Δf = ζf (2x to 3x the thresholds) it is off by > 5% and says so, or gives no number (null
        # with a reason: half-power finds no -3 dB points there; it used to return its starting guess)
        assert warned[-1] and (np.isnan(err[-1]) or abs(err[-1]) > 0.05), (m, err[-1])
    assert main(["study", "stability", "--part", "ema", "--ratio", "0.2", "--methods", "half-power", "--noise", "0.005",
                 "-o", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "stability_ema.json").read_text())
    assert doc["cases"][0]["warned"] is False and abs(doc["cases"][0]["damping_error"]) < 0.015
    assert main(["study", "stability", "--part", "ema", "--resolution", "0.5", "0.25",
                 "-o", str(tmp_path / "bad")]) == 2
    assert not (tmp_path / "bad").exists()
