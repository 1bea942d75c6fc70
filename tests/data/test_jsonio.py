"""hcdamp.data.jsonio: strict JSON (null for non-finite numbers) for every document hcdamp writes."""

import json

import numpy as np
import pytest

from hcdamp.data.jsonio import dumps, finite


def _strict(text):
    def refuse(name):
        raise ValueError(f"non-JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_become_null_at_any_depth():
    doc = {"a": float("nan"), "b": [1.0, float("inf"), {"c": -float("inf")}], "d": (np.nan, 2),
           "e": np.float32(np.nan), "f": np.array([[1.0, np.nan]]), "g": np.int64(3), "h": "NaN", "i": None}
    back = _strict(dumps(doc))
    assert back == {"a": None, "b": [1.0, None, {"c": None}], "d": [None, 2], "e": None, "f": [[1.0, None]],
                    "g": 3, "h": "NaN", "i": None}


def test_finite_values_and_kwargs_pass_through_unchanged():
    doc = {"zeta": 0.0123, "n": 4, "ok": True, "name": "lscf"}
    assert finite(doc) == doc
    assert dumps(doc, sort_keys=True, indent=1) == json.dumps(doc, sort_keys=True, indent=1)
    with pytest.raises(TypeError):
        dumps({"x": object()})  # not JSON-able stays an error, as with json.dumps


def test_jsonio_does_not_import_numpy():
    """The CLI's command modules import jsonio: `hcdamp --help` must stay free of numpy."""
    import subprocess
    import sys

    code = "import sys, hcdamp.data.jsonio; print('numpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
