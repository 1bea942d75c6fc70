"""The wiring (validation.pipeline), ``hcdamp report`` and ``hcdamp demo``, end to end."""

import json

import numpy as np
import pytest

from hcdamp.data import load_sensors
from hcdamp.data.errors import InputError
from hcdamp.ema.netcdf import write_frf
from hcdamp.ema.synth import default_modes, exact_frf
from hcdamp.validation.cli import main
from hcdamp.validation.demo import run_demo
from hcdamp.validation.pipeline import Settings, cache_key
from hcdamp.validation.report.browser import check_images

PAPER_LABELS = ["(1,1)", "(3,1)", "(1,3)", "(3,3)"]


def _exact_frf():
    """Exact transmissibility of the synth's modal model (Table 3 frequencies and damping), 0.5 Hz lines."""
    truth = default_modes(load_sensors())
    f = np.arange(10.0, 1000.0, 0.5)
    return exact_frf(truth, f)


def _cli(capsys, *argv):
    status = main(list(argv))
    out = capsys.readouterr()
    return status, out.out, out.err


def test_settings_reject_bad_input():
    with pytest.raises(InputError, match="unknown identification method"):
        Settings(methods=("polymax",))
    with pytest.raises(InputError, match="band"):
        Settings(band_hz=(500.0, 100.0))


def test_cache_key_changes_with_any_setting():
    a = cache_key("scene", Settings().as_dict())
    assert a == cache_key("scene", Settings().as_dict())
    assert a != cache_key("scene", Settings(resolution_hz=0.25).as_dict())
    assert a != cache_key("scene2", Settings().as_dict())


@pytest.mark.parametrize("argv, message", [
    (["report", "--test", "missing.nc"], "No such file"),
    (["report", "--test", "{empty}"], "not a readable NetCDF"),
    (["report", "--test", "{frf}", "--model", "nowhere.toml"], "No such file"),
    (["report", "--test", "{frf}", "--methods", "polymax"], "unknown identification method"),
    (["report", "--test", "{frf}", "--band", "900", "100"], "band"),
    (["demo", "--duration", "-5"], "duration must be positive"),
])
def test_cli_bad_input_is_one_line_exit_2_and_no_output(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "empty.nc").write_bytes(b"")
    write_frf(_exact_frf(), tmp_path / "frf.nc")
    out = tmp_path / "out"
    argv = [a.replace("{frf}", str(tmp_path / "frf.nc")).replace("{empty}", str(tmp_path / "empty.nc")) for a in argv]
    status, stdout, stderr = _cli(capsys, *argv, *(["-o", str(out)] if argv[0] == "report" else ["--out", str(out)]))
    assert status == 2
    assert stdout == ""
    assert len(stderr.strip().splitlines()) == 1 and message in stderr
    assert not out.exists()


@pytest.mark.slow
def test_cli_report_from_an_frf_file(tmp_path, capsys):
    write_frf(_exact_frf(), tmp_path / "frf.nc")
    status, stdout, stderr = _cli(capsys, "report", "--test", str(tmp_path / "frf.nc"), "--methods", "lscf",
                                  "-o", str(tmp_path / "rep"))
    assert status == 0, stderr
    assert "report.html" in stdout
    doc = json.loads((tmp_path / "rep" / "report.json").read_text())
    bare = {"(1,1)": (162.7, 0.0227), "(3,1)": (541.4, 0.0142), "(1,3)": (601.3, 0.0158), "(3,3)": (884.5, 0.0098)}
    found = {m["model_label"]: m["methods"]["lscf"] for m in doc["modes"] if m["model_label"] in bare}
    assert sorted(found) == sorted(bare)
    for label, (fn, zeta) in bare.items():
        # exact data: LSCF + LSFD refinement recovers Table 3 to 0.1% / 1%
        assert found[label]["frequency_hz"] == pytest.approx(fn, rel=1e-3)
        assert found[label]["damping_ratio"] == pytest.approx(zeta, rel=1e-2)
    n, problems = check_images((tmp_path / "rep" / "report.html").read_text())
    assert problems == [] and n >= 7
    # like for like: the bare-plate test through the model's protocol recovers Table 3 by every estimator
    # (exact data: within 1%), with a small spread
    lfl = {r["label"]: r for r in doc["likeforlike"]}
    assert sorted(lfl) == sorted(bare)
    html = (tmp_path / "rep" / "report.html").read_text()
    assert "Damping like for like" in html
    for label, (fn, zeta) in bare.items():
        test = lfl[label]["test"]
        for e in ("half-power", "circle", "lscf"):
            assert test["damping_by_estimator"][e] == pytest.approx(zeta, rel=1e-2), (label, e)
        assert test["identification_spread_relative"] < 0.02
        model = lfl[label]["model"]
        assert model["damping_by_estimator"]["linearised"] == pytest.approx(
            next(m["model_damping_ratio"] for m in doc["modes"] if m["model_label"] == label), rel=1e-9)


def test_peak_equivalent_damping_of_a_test_that_is_the_bare_model(tmp_path, capsys):
    """The bare plate's own L0 FRFs as the test: T_test = T_bare at every sensor, so its peak-equivalent damping
    is the bare damping (to 1e-9); the model (75% fill, particles as rigid mass) has lower peaks at the
    centre sensor, and its linearised value stays the bare damping (L0 adds no damping)."""
    frf = tmp_path / "bare.nc"
    assert main(["simulate", "--fidelity", "L0", "--fill", "0", "-o", str(frf)]) == 0
    capsys.readouterr()
    status, _, stderr = _cli(capsys, "report", "--test", str(frf), "--methods", "lscf", "-o", str(tmp_path / "rep"))
    assert status == 0, stderr
    doc = json.loads((tmp_path / "rep" / "report.json").read_text())
    for r in doc["likeforlike"]:
        assert r["test"]["peak_transmissibility"] == pytest.approx(r["peak_transmissibility_bare"], rel=1e-9)
        assert r["test"]["zeta_peak_equivalent"] == pytest.approx(r["damping_ratio_bare"], rel=1e-9)
        assert r["model"]["damping_by_estimator"]["linearised"] == pytest.approx(r["damping_ratio_bare"], rel=1e-9)
        for e in ("half-power", "circle", "lscf"):
            assert r["test"]["damping_by_estimator"][e] == pytest.approx(r["damping_ratio_bare"], rel=0.025)


@pytest.mark.slow
@pytest.mark.long
def test_demo_end_to_end_and_cache_reuse(tmp_path, rng_seed):
    res = run_demo(tmp_path / "out", duration_s=25.0, seed=rng_seed(0), progress=False)
    assert res["report"].is_file() and res["pdf"].is_file()
    assert res["recording_uff"].stat().st_size > 14 * 25 * 12800 * 4  # 14 float32 channels of 25 s
    table = res["table"]
    labels = list(table["model_label"].values)
    assert all(lab in labels for lab in PAPER_LABELS)
    n, problems = check_images(res["report"].read_text())
    assert problems == [] and n == 9  # 4 FRF + stabilization + MAC + shapes + Table 5 + speed
    html = res["report"].read_text()
    assert f"virtual test {res['fidelity']}" in html
    second = run_demo(tmp_path / "out", duration_s=25.0, seed=rng_seed(0), progress=False)
    assert {"truth.nc", "recording.nc", "frf.nc", "modes_lscf.nc"} <= set(second["reused"])
    np.testing.assert_allclose(second["table"]["frequency"].values, table["frequency"].values)


@pytest.mark.slow
@pytest.mark.long
def test_report_of_the_demo_recording_against_its_own_model(tmp_path, capsys, rng_seed):
    """UFF 58b recording of an L1 virtual test, reported against the L1 model: the correlation must close."""
    res = run_demo(tmp_path / "demo", duration_s=40.0, seed=rng_seed(0), progress=False)
    if res["fidelity"] != "L1":
        pytest.skip("no L1 map in this checkout: the virtual test is L0")
    status, stdout, stderr = _cli(capsys, "report", "--test", str(res["recording_uff"]), "--model", "builtin",
                                  "--fidelity", "L1", "--methods", "lscf", "-o", str(tmp_path / "rep"))
    assert status == 0, stderr
    doc = json.loads((tmp_path / "rep" / "report.json").read_text())
    rows = {m["model_label"]: m for m in doc["modes"]}
    assert set(PAPER_LABELS) <= set(rows)
    for label in PAPER_LABELS:
        r = rows[label]
        # Same modal model on both sides; only the sweep (40 s), Welch estimation and 2% noise differ.
        assert r["mac"] > 0.99
        assert abs(r["delta_f_percent"]) < 0.5
        assert r["methods"]["lscf"]["damping_ratio"] == pytest.approx(r["model_damping_ratio"], rel=0.05)
