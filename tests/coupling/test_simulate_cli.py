"""``hcdamp simulate``: the JSON contract, L0 on the bare plate, bad input."""

import json

import pytest

from data import load_bare_modes
from validation.cli import main


def test_l0_bare_plate_reproduces_table3(capsys, tmp_path):
    out = tmp_path / "frf.nc"
    assert main(["simulate", "--fidelity", "L0", "--fill", "0", "--json", "-o", str(out)]) == 0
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


def test_l1_goes_through_the_surrogate_with_the_same_contract(capsys):
    assert main(["simulate", "--fidelity", "L1", "--fill", "0.75", "--json"]) == 0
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
            "kind=stepped-sine,frequencies_hz=100,dwell_s=0.01", "--checkpoint", str(ckpt), "--resume", "--json"]
    assert main(argv) == 2
    assert "not an hcdamp checkpoint" in capsys.readouterr().err
