"""Shared foundation: the FE-model container, atomic output and the CLI's error contract."""

import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp
import xarray as xr

from hcdamp.data.atomic import atomic_path, write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.data.femodel import FEModel, dof_table
from hcdamp.validation.cli import main


def _dofs(n):
    return dof_table(np.arange(n), np.zeros(n), np.zeros(n), ["UZ"] * n)


def test_femodel_validates_shapes_symmetry_and_mass():
    K = sp.diags([2.0, 2.0, 2.0]) - sp.diags([1.0, 1.0], 1) - sp.diags([1.0, 1.0], -1)
    FEModel(sp.eye(3), K, _dofs(3))
    with pytest.raises(InputError, match="DOF table has 2"):
        FEModel(sp.eye(3), K, _dofs(2))
    with pytest.raises(InputError, match="not symmetric"):
        FEModel(sp.eye(3), K + sp.csr_matrix(([1.0], ([0], [2])), shape=(3, 3)), _dofs(3))
    with pytest.raises(InputError, match="positive definite"):
        FEModel(sp.diags([1.0, 0.0, 1.0]), K, _dofs(3))
    with pytest.raises(InputError, match="square"):
        FEModel(sp.csr_matrix((3, 2)), K, _dofs(3))


def test_dof_table_rejects_unknown_labels():
    with pytest.raises(InputError, match="unknown DOF labels"):
        dof_table([1], [0.0], [0.0], ["UX"])


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.nc"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_write_netcdf_round_trips_complex(tmp_path):
    ds = xr.Dataset({"h": ("f", np.array([1 + 2j, 3 - 1j]))}, coords={"f": [1.0, 2.0]})
    write_netcdf(ds, tmp_path / "a.nc")
    back = xr.load_dataset(tmp_path / "a.nc", engine="h5netcdf")
    np.testing.assert_array_equal(back.h.values, ds.h.values)
    assert [p.name for p in tmp_path.iterdir()] == ["a.nc"]


def test_cli_usage_error_is_one_line_and_status_2():
    proc = subprocess.run(
        [sys.executable, "-m", "hcdamp.validation.cli", "no-such-command"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("hcdamp: error:")
    assert "Traceback" not in proc.stderr


def test_cli_main_without_command_exits_2():
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2


def test_cli_imports_only_the_named_command():
    """``hcdamp cell --help`` must not load the other commands' stacks (EMA, expansion, coupling)."""
    code = ("import sys\nfrom hcdamp.validation.cli import main\n"
            "try:\n    main(['cell', '--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('hcdamp.ema', 'hcdamp.expansion', 'hcdamp.dem.coupling', 'hcdamp.validation.commands.frf') "
            "if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"
    assert "--fill" in proc.stdout


def test_every_subcommand_help_formats():
    """Every (sub)subcommand's --help renders (argparse %-expands help strings: a bare % breaks it)."""
    import argparse

    from hcdamp.validation.cli import build_parser

    def walk(parser, path):
        assert parser.format_help(), path
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield from walk(sub, path + [name])
        yield path

    paths = list(walk(build_parser(), ["hcdamp"]))
    assert ["hcdamp", "surrogate", "table5"] in paths and len(paths) > 12
