"""``hcdamp plate``: JSON contract, export, and bad input -> exit 2 with one stderr line, no output."""

import json

import pytest

from hcdamp.dem.plate import read_matrix_market
from hcdamp.validation.cli import main


def test_modes_json_contract(capsys):
    assert main(["plate", "modes", "--mesh", "14x13", "--count", "5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mass_kg"] == pytest.approx(4.032, rel=1e-3)
    assert out["dofs"] == 3 * 13 * 12
    assert [m["index"] for m in out["modes"]] == [1, 2, 3, 4, 5]
    assert out["modes"][0]["label"] == "(1,1)"
    assert 150 < out["modes"][0]["frequency_hz"] < 180


def test_export_writes_readable_model(tmp_path, capsys):
    assert main(["plate", "export", str(tmp_path / "fe"), "--mesh", "6x5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    fe = read_matrix_market(tmp_path / "fe")
    assert fe.K.shape == (out["dofs"], out["dofs"]) == (3 * 5 * 4, 3 * 5 * 4)


def test_update_json(capsys):
    argv = ["plate", "update", "--measured", "166,560", "--labels", "(1,1),(3,1)", "--params", "gxz", "--mesh", "10x8"]
    assert main(argv + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [m["label"] for m in out["modes"]] == ["(1,1)", "(3,1)"]
    assert out["params"][0]["name"] == "gxz"
    assert out["max_abs_residual"] == pytest.approx(max(abs(m["residual"]) for m in out["modes"]))


@pytest.mark.parametrize(
    "argv",
    [
        ["plate", "modes", "--mesh", "5y3"],
        ["plate", "modes", "--mesh", "1x4"],
        ["plate", "modes", "--mesh", "6x6", "--count", "0"],
        ["plate", "modes", "--mesh", "6x6", "--edge-stiffness", "-1"],
        ["plate", "update", "--measured", "160,abc", "--mesh", "6x6"],
        ["plate", "update", "--measured", "160,540", "--mesh", "6x6"],
        ["plate", "update", "--measured", "160", "--labels", "1-1", "--mesh", "6x6"],
        ["plate", "update", "--measured", "160", "--labels", "(1,1)", "--params", "foo", "--mesh", "6x6"],
        ["plate", "frobnicate"],
    ],
)
def test_bad_input_exit_2_one_line(argv, capsys):
    with pytest.raises(SystemExit) if argv[1] == "frobnicate" else _no_raise() as exc:
        status = main(argv)
    status = exc.value.code if argv[1] == "frobnicate" else status
    err = capsys.readouterr()
    assert status == 2
    assert err.out == ""
    assert len(err.err.strip().splitlines()) == 1 and err.err.startswith("hcdamp: error:")


def test_export_bad_mesh_leaves_nothing(tmp_path, capsys):
    target = tmp_path / "fe"
    assert main(["plate", "export", str(target), "--mesh", "axb"]) == 2
    assert not target.exists() and list(tmp_path.iterdir()) == []
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_export_onto_a_file_is_refused(tmp_path, capsys):
    target = tmp_path / "fe"
    target.write_text("not a folder")
    assert main(["plate", "export", str(target), "--mesh", "4x4"]) == 2
    assert target.read_text() == "not a folder" and [p.name for p in tmp_path.iterdir()] == ["fe"]
    capsys.readouterr()


class _no_raise:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False
