"""`hcdamp study representation`, lazy imports, and the CLI's method list."""

import json
import subprocess
import sys

import numpy as np

from hcdamp.validation.cli import main
from hcdamp.validation.commands.study import EMA_METHODS, PARTS


def test_representation_cli_table_json_png(tmp_path, capsys):
    assert main(["study", "representation", "--quick", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "mean |err|" in out and "matching acting cells" in out
    doc = json.loads((tmp_path / "representation_l1.json").read_text())
    assert (tmp_path / "representation_l1.png").stat().st_size > 10_000
    errors = {e["acting_cells"]: e for e in doc["errors"]}
    # BENCHMARKS.md (representation): 0 cells is the bare plate (under-damped, ~34% mean error), all 2400
    # over-damp 2-5x (mean > 100%), ~350 cells (the paper-literal count) lands between (< 25%).
    assert errors[2400.0]["mean_abs_error"] > 1.0
    assert errors[350.0]["mean_abs_error"] < 0.25 < errors[0.0]["mean_abs_error"]
    assert all(e["count"] == 12 for e in doc["errors"])  # 3 fills x 4 modes with an experiment
    bare = [c for c in doc["cases"] if c["acting_cells"] == 0.0]
    assert all(c["damping_ratio"] < c["exp"] for c in bare)
    matched = [m["acting_cells"] for m in doc["match"] if m["status"] == "match"]
    assert matched and all(0 < n < 2400 for n in matched)


def test_study_commands_import_nothing_heavy():
    """`hcdamp --help` imports every command module: the study ones must not pull in the science."""
    code = ("import sys, hcdamp.validation.commands.study, hcdamp.validation.commands.reproduce; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib' "
            "or m.startswith(('hcdamp.ema', 'hcdamp.dem', 'hcdamp.expansion', 'hcdamp.validation.studies'))))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout.strip() == "[]", run.stdout + run.stderr


def test_cli_method_list_is_ema_modal_methods():
    from hcdamp.ema.modal import METHODS

    assert EMA_METHODS == METHODS
    assert set(PARTS) == {"tradeoff", "stability", "representation", "hypotheses"}
    assert np.all([len(p) >= 1 for p in PARTS.values()])


def test_hypotheses_cli_reaches_the_scoring(tmp_path, capsys, monkeypatch):
    """`hcdamp study hypotheses` got as far as its progress bar and died there with a TypeError traceback
    (the bar was built without the command's arguments); the scoring is replaced here by a stop."""
    import hcdamp.validation.studies.hypotheses as H
    from hcdamp.data.errors import InputError

    def stop(*a, **k):
        raise InputError("stopped by the test")

    monkeypatch.setattr(H, "score_hypotheses", stop)
    assert main(["study", "hypotheses", "--quick", "--no-progress", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err] and "stopped by the test" in err


def _strict(text):
    """json.loads that refuses NaN/Infinity (not JSON; many parsers reject them)."""
    def refuse(name):
        raise ValueError(f"non-JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def test_study_json_has_null_not_nan(tmp_path, capsys, monkeypatch):
    """A failed estimate in a study's document (NaN) is written and printed as null: both outputs stay JSON."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hcdamp.validation.commands import study

    def runner(args, methods):
        doc = {"cases": [{"damping_ratio": float("nan"), "error": np.float64(np.inf), "cpu_s": 1.5,
                          "ci": [np.nan, 0.02]}]}
        study._publish(args, "representation_l1", doc, plt.figure(), ["one case"])
        return doc

    monkeypatch.setitem(study._RUNNERS, ("representation", "l1"), runner)
    assert main(["study", "representation", "--quick", "--json", "-o", str(tmp_path)]) == 0
    printed = _strict(capsys.readouterr().out)
    written = _strict((tmp_path / "representation_l1.json").read_text())
    for doc in (printed, written):
        assert doc["cases"][0] == {"damping_ratio": None, "error": None, "cpu_s": 1.5, "ci": [None, 0.02]}
