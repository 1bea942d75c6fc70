"""``hcdamp simulate``: the JSON contract, L0 on the bare plate, bad input."""

import json

import pytest

from hcdamp.data import load_bare_modes
from hcdamp.validation.cli import main


def test_l0_bare_plate_reproduces_table3(capsys, tmp_path):
    out = tmp_path / "frf.nc"
    # the model's own (linearised) value: Table 3 exactly; the identified ones are tested below
    assert main(["simulate", "--fidelity", "L0", "--fill", "0", "--json", "--estimator", "linearised",
                 "-o", str(out)]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["fidelity"] == "L0"
    assert res["particle_mass_kg"] == 0.0
    t3 = load_bare_modes()
    by_label = {m["label"]: m for m in res["modes"]}
    for label, f, z in zip(t3.label.values, t3.frequency.values, t3.damping_ratio.values):
        assert by_label[label]["frequency_hz"] == pytest.approx(f, rel=0.05)
        assert by_label[label]["damping_ratio"] == z
    assert out.exists()


def test_l0_particles_lower_the_frequencies(capsys):
    assert main(["simulate", "--fidelity", "L0", "--fill", "0.75", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["particles_per_cell"] == [27]
    # 2400 cells lumped on the points of the patch grid, each carrying its share
    assert res["cells_per_representative"] == [2400 / res["points_per_patch"][0]]
    assert res["particle_mass_kg"] == pytest.approx(0.3203, rel=1e-3)
    f11 = {m["label"]: m["frequency_hz"] for m in res["modes"]}["(1,1)"]
    assert f11 < 0.9 * 162.7


def test_fidelity_auto_records_the_plan_in_json(capsys):
    """--fidelity auto at 0.01 g: the beds stay below lift-off, so the plan runs L0 and says why."""
    argv = ["simulate", "--fidelity", "auto", "--excitation", "amplitude_g=0.01", "--json"]
    assert main(argv) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["fidelity"] == "L0" and res["plan"]["fidelity"] == "L0" and res["plan"]["requested"] == "auto"
    assert "below lift-off" in res["plan"]["reason"] and res["plan"]["checks"]["peak_cell_accel_g"] < 0.8
    assert main(["simulate", "--fidelity", "L0", "--excitation", "amplitude_g=0.01", "--json"]) == 0
    same = json.loads(capsys.readouterr().out)
    assert same["plan"]["reason"] == "requested" and same["modes"] == res["modes"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--fill", "75"], "fill fraction"),
        (["--patch=0.7,0"], "reaches off"),
        (["--patch=0,0", "--patch=0.1,0"], "overlaps"),
        (["--patch", "a,b"], "X,Y"),
        (["--excitation", "kind=linear-sweep,f0_hz=10,f1_hz=7000,duration_s=1"], "Nyquist"),
        (["--excitation", "f1_hz"], "KEY=VALUE"),
        (["--resume"], "L2"),
        (["--harmonics", "2"], "L1 only"),
        (["--checkpoint-every", "5"], "L2 only"),
        (["--fidelity", "L2", "--fill", "0", "--checkpoint-every", "0"], "checkpoint interval"),
        (["--fidelity", "L2", "--fill", "0", "--checkpoint-every", "-3"], "checkpoint interval"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_file(argv, message, capsys, tmp_path):
    out = tmp_path / "x.nc"
    assert main(["simulate", *argv, "-o", str(out), "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    import re

    assert re.search(message, err)
    assert not out.exists()


@pytest.mark.parametrize("harmonics", ["1", "2"])
def test_l1_goes_through_the_surrogate_with_the_same_contract(harmonics, capsys):
    # the linearised damping (the default damping_ratio is half-power, which fails on (3,1): tested below)
    assert main(["simulate", "--fidelity", "L1", "--fill", "0.75", "--harmonics", harmonics, "--json",
                 "--estimator", "linearised"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert {"fidelity", "modes", "cpu_s", "particles_per_cell", "cells_per_representative", "particle_mass_kg"} <= set(res)
    bare = dict(zip(load_bare_modes().label.values, load_bare_modes().damping_ratio.values))
    for m in res["modes"]:  # particles only add damping
        assert m["damping_ratio"] > bare[m["label"]]


def test_resume_from_a_foreign_checkpoint_exits_2(tmp_path, capsys):
    ckpt = tmp_path / "c.npz"
    import numpy as np

    np.savez(ckpt, x=np.zeros(3))
    argv = ["simulate", "--fidelity", "L2", "--fill", "0", "--excitation",
            "kind=linear-sweep,f0_hz=100,f1_hz=200,duration_s=2", "--checkpoint", str(ckpt), "--resume", "--json"]
    assert main(argv) == 2
    assert "not an hcdamp checkpoint" in capsys.readouterr().err


def _small_scene(tmp_path):
    """The paper's scene on the 14x13 mesh (cheap modal plate)."""
    from hcdamp.dem.coupling.scene import read_scene_dict

    d = read_scene_dict()
    path = tmp_path / "small.toml"
    path.write_text(f'[plate]\nmesh = "14x13"\n[[patch]]\ncentre_m = [0.0, 0.0]\nfill = {d["patch"][0]["fill"]}\n'
                    '[excitation]\nkind = "stepped-sine"\namplitude_g = 0.5\nfrequencies_hz = [150.0, 165.0]\n'
                    'dwell_s = 0.05\n')
    return str(path)


def test_l2_recording_as_uff58b_round_trips_to_the_netcdf(tmp_path, capsys):
    import numpy as np
    import xarray as xr

    from hcdamp.ema.uff import read_recording_uff

    uff, nc = tmp_path / "rec.uff", tmp_path / "rec.nc"
    for out in (uff, nc):  # the bare-plate L2 run is deterministic: both files hold the same recording
        main(["simulate", _small_scene(tmp_path), "--fidelity", "L2", "--fill", "0", "--no-progress", "--json",
              "-o", str(out)])  # the identification of so short a record may refuse (exit 2): the file is written first
        capsys.readouterr()
    assert uff.read_bytes()[:6].strip() == b"-1"
    a, b = read_recording_uff(uff), xr.load_dataset(nc, engine="h5netcdf")
    assert [str(c) for c in a.channel.values] == [str(c) for c in b.channel.values]
    assert a.attrs["fs"] == b.attrs["fs"] == 12800.0
    assert list(a.is_reference.values) == list(b.is_reference.values) and str(a.unit.values[0]) == "g"
    assert [str(d) for d in a.direction.values] == [str(d) for d in b.direction.values]
    np.testing.assert_array_equal(a.accel.values, b.accel.values)  # float32 both: exact
    assert a.sizes["time"] == int(round(0.1 * 12800)) and float(np.abs(b.accel.values).max()) > 0.4


def test_l0_frfs_as_uff58b(tmp_path, capsys):
    import numpy as np
    import xarray as xr

    from hcdamp.ema.uff import read_frf_uff

    uff, nc = tmp_path / "frf.unv", tmp_path / "frf.nc"
    for out in (uff, nc):
        assert main(["simulate", _small_scene(tmp_path), "--fidelity", "L0", "--json", "-o", str(out)]) == 0
    capsys.readouterr()
    a, b = read_frf_uff(uff), xr.load_dataset(nc, engine="h5netcdf")
    np.testing.assert_allclose(a.frequency.values, b.frequency.values, rtol=1e-9)
    np.testing.assert_array_equal(a.frf.values, b.frf.values)


@pytest.mark.parametrize("argv, every", [(["--checkpoint-every", "2.5"], 2.5), ([], 180.0)])
def test_checkpoint_every_reaches_the_l2_run(argv, every, tmp_path, monkeypatch, capsys):
    import hcdamp.dem.coupling.transient as transient
    from hcdamp.data.errors import InputError

    seen = {}

    def fake(scene, **kw):  # stands in for the coupled run: records what the CLI asked for
        seen.update(kw)
        raise InputError("stopped by the test")

    monkeypatch.setattr(transient, "simulate_l2", fake)
    out = tmp_path / "rec.nc"
    assert main(["simulate", _small_scene(tmp_path), "--fidelity", "L2", "-o", str(out), *argv]) == 2
    assert "stopped by the test" in capsys.readouterr().err
    assert seen["checkpoint_every_s"] == every
    assert seen["checkpoint"] == str(out) + ".ckpt.npz"


def test_the_checkpoint_outlives_a_failed_output_write(tmp_path, monkeypatch):
    # the run removes its checkpoint only once the recording is stored: a kill (here a failed
    # write) in between still resumes, to the same recording
    import numpy as np

    import hcdamp.validation.simulate as vs
    from hcdamp.dem.coupling.scene import scene_from_dict
    from hcdamp.dem.coupling.transient import simulate_l2

    scene = scene_from_dict({"plate": {"mesh": "14x13"}, "patch": [], "modes": {"max_frequency_hz": 600.0},
                             "excitation": {"kind": "stepped-sine", "frequencies_hz": [150.0], "dwell_s": 0.03}})
    out = tmp_path / "rec.nc"
    ckpt = tmp_path / "rec.nc.ckpt.npz"

    def boom(data, output):
        raise OSError("disk full")

    monkeypatch.setattr(vs, "write_output", boom)
    with pytest.raises(OSError, match="disk full"):
        vs._simulate_l2(scene, out, None, False, False, 1e-9)  # a checkpoint after every chunk
    assert ckpt.exists() and not out.exists()
    monkeypatch.undo()
    resumed = vs._simulate_l2(scene, out, None, True, False)
    assert np.array_equal(resumed.accel.values, simulate_l2(scene, progress=False).accel.values)
    assert out.exists() and not ckpt.exists()


# --- damping like for like (validation.likeforlike): every estimator through the EMA protocol ---------------

ESTIMATORS = ("half-power", "circle", "lscf", "linearised")


def _simulate(capsys, *argv):
    assert main(["simulate", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("fill", ["0", "0.75"])
def test_on_a_linear_model_every_estimator_returns_the_model_damping(fill, capsys):
    """L0 is linear (bare plate, or particles as rigid mass): half-power, circle and LSCF on its FRFs give the
    modal damping back within 2.5% (measured: <= 1.6%, (1,3) half-power beside (3,1)), and the spread is small."""
    res = _simulate(capsys, "--fidelity", "L0", "--fill", fill)
    assert res["protocol"]["estimator"] == "half-power"
    for m in res["modes"]:
        by = m["damping_by_estimator"]
        assert set(by) == set(ESTIMATORS) and m["damping_by_estimator_reason"] == {}
        for e in ("half-power", "circle", "lscf"):
            assert by[e] == pytest.approx(by["linearised"], rel=0.025), (m["label"], e)
        assert m["damping_ratio"] == by["half-power"] and m["estimator"] == "half-power"
        assert m["identification_spread_relative"] < 0.03
        assert set(m["peak_transmissibility"]) == set(m["zeta_peak_equivalent"]) == set(m["peak_transmissibility_bare"])
    if fill == "0":  # the bare plate against itself: T_bare / T = 1 at every sensor
        for m in res["modes"]:
            for s, z in m["zeta_peak_equivalent"].items():
                assert z == pytest.approx(m["damping_ratio_bare"], rel=1e-9), s


@pytest.fixture(scope="module")
def l1_75():
    """L1 at 75% fill, default estimator and LSCF (strongly nonlinear (1,1) and (3,1))."""
    import contextlib
    import io

    out = {}
    for est in (None, "lscf"):  # module scope: capsys is per test, so stdout is captured here
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(["simulate", "--fidelity", "L1", "--fill", "0.75", "--json"]
                        + (["--estimator", est] if est else [])) == 0
        out[est] = json.loads(buf.getvalue())
    return out


def test_strongly_nonlinear_l1_mode_has_a_large_reported_spread(l1_75):
    """(1,1) at 75% fill: the bed's loss depends on amplitude, so the estimators disagree (measured: half-power
    0.188, circle 0.116, linearised 0.150 - the spread over the median above 30%); the linear (3,3) agrees
    within 25% (measured 21%)."""
    by_label = {m["label"]: m for m in l1_75[None]["modes"]}
    assert by_label["(1,1)"]["identification_spread_relative"] > 0.3
    z = [v for k, v in by_label["(1,1)"]["damping_by_estimator"].items() if k != "linearised" and v is not None]
    assert by_label["(1,1)"]["identification_spread"] == pytest.approx(max(z) - min(z), rel=1e-12)
    assert by_label["(3,3)"]["identification_spread_relative"] < 0.25


def test_a_failed_chosen_estimator_gives_null_damping_with_its_reason(l1_75):
    """(3,1) at 75% fill has no mode-indicator peak in its band: half-power and circle fail, with the reason."""
    m = {m["label"]: m for m in l1_75[None]["modes"]}["(3,1)"]
    assert m["damping_by_estimator"]["half-power"] is None and m["damping_ratio"] is None
    assert "no resonance peak" in m["damping_by_estimator_reason"]["half-power"]
    assert m["reason"] == m["damping_by_estimator_reason"]["half-power"]
    assert m["damping_by_estimator"]["linearised"] > 0.05  # the model itself has a value


def test_the_estimator_option_picks_the_matching_entry(l1_75):
    for est, res in l1_75.items():
        assert res["protocol"]["estimator"] == (est or "half-power")
        for m in res["modes"]:
            assert m["damping_ratio"] == m["damping_by_estimator"][est or "half-power"]
    a, b = ({m["label"]: m for m in l1_75[k]["modes"]} for k in (None, "lscf"))
    assert a["(1,1)"]["damping_ratio"] != b["(1,1)"]["damping_ratio"] or a["(1,1)"]["damping_ratio"] is None
    for label in a:  # the estimates do not depend on which one is reported
        assert a[label]["damping_by_estimator"] == b[label]["damping_by_estimator"]


def test_hcdamp_modal_applies_the_same_protocol_to_the_written_frfs(tmp_path, capsys):
    """Like for like: the virtual test's FRFs written to a file and read back as a measurement, through
    ``hcdamp modal --expect`` (40 bootstrap replicas, as for a test), give the damping simulate reports
    (1 replica: the point estimates do not depend on the replicas) - to 1e-9."""
    out = tmp_path / "frf.nc"
    res = _simulate(capsys, "--fidelity", "L0", "--fill", "0.75", "-o", str(out))
    f = [str(m["frequency_hz"]) for m in res["modes"]]
    labels = [m["label"] for m in res["modes"]]
    assert main(["modal", str(out), "--expect", *f, "--labels", *labels, "--method", "circle", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["protocol"] == {k: v for k, v in res["protocol"].items() if k in doc["protocol"]}
    for a, b in zip(res["modes"], doc["modes"]):
        assert b["label"] == a["label"] and b["damping_ratio"] == b["damping_by_estimator"]["circle"]
        for e in ("half-power", "circle", "lscf"):
            assert b["damping_by_estimator"][e] == pytest.approx(a["damping_by_estimator"][e], rel=1e-9)
        assert b["band_hz"] == pytest.approx(a["band_hz"], rel=1e-12)


def test_modal_expect_refuses_a_modes_file_and_mismatched_labels(tmp_path, capsys):
    out = tmp_path / "frf.nc"
    _simulate(capsys, "--fidelity", "L0", "--fill", "0", "-o", str(out))
    for argv, text in ((["--expect", "160", "-o", str(tmp_path / "m.nc")], "drop -o"),
                       (["--expect", "160", "540", "--labels", "a"], "one name per")):
        assert main(["modal", str(out), *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and text in err
    assert not (tmp_path / "m.nc").exists()


def test_l2_modes_have_no_linearised_value_and_the_interval_of_the_chosen_estimator():
    """like_for_like on L2 terms (here fed L0's exact FRFs as if estimated from a recording): 'linearised' is
    null with its reason, and damping_ratio_ci is the chosen estimator's interval, around its value."""
    from hcdamp.dem.coupling.scene import read_scene_dict, scene_from_dict
    from hcdamp.validation.commands.simulate import apply_overrides
    from hcdamp.validation.likeforlike import like_for_like
    from hcdamp.validation.simulate import run_fidelity

    d = apply_overrides(read_scene_dict(), fill=0.0)
    modes, frf, _ = run_fidelity(scene_from_dict(d), "L0")
    l2 = [dict(m, damping_ratio_ci=[0.0, 1.0], reason="from the whole-band estimate") for m in modes]
    out = like_for_like(l2, frf, modes, frf, "L2", "lscf")
    for m in out:
        assert m["damping_by_estimator"]["linearised"] is None
        assert "no linearised" in m["damping_by_estimator_reason"]["linearised"]
        lo, hi = m["damping_ratio_ci"]
        assert lo < m["damping_ratio"] < hi and hi - lo < 0.5 * m["damping_ratio"]
        assert "reason" not in m and m["damping_ratio"] == m["damping_by_estimator"]["lscf"]
