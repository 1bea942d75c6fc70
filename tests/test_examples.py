"""Every example script of the documentation (docs/examples/*.py) runs and passes its own checks.

The examples assert what they show (identified damping against the synthetic truth, MAC of the
expansion against the FE shape, round trips of the file formats, L1 damping above the bare plate's),
so a change that breaks the documented behaviour fails here.
"""

import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "docs" / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script, capsys):
    runpy.run_path(str(script), run_name="__main__")
    assert capsys.readouterr().out.strip()  # every example prints its result
