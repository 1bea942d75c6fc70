"""The README's first Python example runs as printed, from a folder that holds a user's own ``data/``
and ``validation/`` packages (the names hcdamp's subpackages have: they must not shadow them)."""

from pathlib import Path
import re
import subprocess
import sys

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def first_python_block(text):
    """The first fenced ``python`` block of a Markdown text."""
    m = re.search(r"^```python\n(.*?)^```", text, re.S | re.M)
    assert m, "the README has no ```python block"
    return m.group(1)


@pytest.mark.slow
def test_readme_example_runs_beside_a_users_data_and_validation_folders(tmp_path):
    for name in ("data", "validation", "ema", "dem"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text("raise ImportError('the user folder was imported')\n")
    (tmp_path / "example.py").write_text(first_python_block(README.read_text()))
    run = subprocess.run([sys.executable, "example.py"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == ["(1,1)", "(3,1)", "(1,3)", "(3,3)"], run.stdout
    # the paper's four excited modes with particles: frequencies below the bare plate's (Table 3),
    # damping ratios above the bare plate's 1-2 % (Table 5's test: 1.5-4.3 % at 75 % fill)
    for ln, bare_hz in zip(lines, (162.7, 541.4, 601.3, 884.5)):
        f, zeta = float(ln.split()[1]), float(ln.split()[-1])
        assert 0.85 * bare_hz < f < bare_hz, ln
        assert 0.01 < zeta < 0.5, ln
