"""Warnings only where the estimate is at risk: few false alarms on clean modes, no miss on known failures.

The rates are defined in :mod:`hcdamp.validation.studies.estimator_warnings`; the bench
``tests/bench/bench_estimator_failures.py`` measures them over many seeds
(docs/notes/2026-12-19-estimator-failures.md).  Before the fix of the default band and of the
per-mode notes, every mode of a clean case with an unknown window was flagged.
"""

import numpy as np
import pytest

from hcdamp.ema import modal
from hcdamp.validation.studies import estimator_warnings as ew

#: Largest false-alarm count per method over the 15 accurate-mode estimates of three clean cases.  The bench
#: measured 0 of 100 per method on 20 clean cases (Wilson 95% upper bound 3.7%); at 3.7%, 3 or more of 15
#: happen with probability 1.7%, so 2 leaves room for another platform's rounding without letting "every
#: mode warned" (the defect: 15 of 15) pass.
MAX_FALSE_ALARMS = 2


@pytest.fixture(scope="module")
def clean_rows():
    return [r for seed in (0, 1, 2) for r in ew.score(*ew.clean_case(seed), n_bootstrap=10)]


@pytest.mark.parametrize("method", modal.METHODS)
def test_false_alarms_on_clean_modes(clean_rows, method):
    r = ew.rates(clean_rows, method)
    assert r["accurate"] + r["failures"] == 15
    assert r["failures"] == 0, [x for x in clean_rows if x["method"] == method and x["status"] != "accurate"]
    assert r["false_alarms"] <= MAX_FALSE_ALARMS, r


@pytest.fixture(scope="module")
def failure_rows():
    return {name: ew.score(truth, frf, band, n_bootstrap=10) for name, truth, frf, band in ew.failure_cases(0)}


def test_every_known_failure_is_flagged_or_null(failure_rows):
    """Resolution Δf ≥ ζf/2, 10-20% noise, two modes 1-2 ζf apart: a wrong or lost estimate always says so."""
    silent = [(name, r) for name, rows in failure_rows.items() for r in rows
              if r["status"] != "accurate" and not r["flagged"]]
    assert not silent, silent
    # the cases are failures indeed: the SDOF methods cannot resolve 1 zf, half-power not Δf = ζf
    assert any(r["status"] != "accurate" for r in failure_rows["separation 1 zf"] if r["method"] == "half-power")
    assert any(r["status"] != "accurate" for r in failure_rows["resolution 1"] if r["method"] == "half-power")


def test_rates_count_what_they_say():
    rows = [{"method": "m", "status": "accurate", "flagged": True},
            {"method": "m", "status": "accurate", "flagged": False},
            {"method": "m", "status": "wrong", "flagged": False},
            {"method": "m", "status": "null", "flagged": True}]
    r = ew.rates(rows)
    assert (r["accurate"], r["false_alarms"], r["failures"], r["misses"]) == (2, 1, 2, 1)
    assert np.isclose(r["false_alarm_rate"], 0.5) and np.isclose(r["miss_rate"], 0.5)
