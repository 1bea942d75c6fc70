"""The thresholds of expansion.diagnostics against the study they come from.

tests/expansion/data/threshold_*.csv is the output of
``tests/bench/bench_expansion_thresholds.py --write tests/expansion/data``
(validation.studies.expansion_stability.threshold_study on the built-in 56x52 plate: truth with
G_xz -15%, G_yz +10%, densities +5%, 13 sensors (off-node except 5 of the default layout), 2% noise, 4 structured + 8 random
layouts).  The fast tests re-evaluate the code's warnings on the recorded diagnostics; the
slow one re-runs the default layout and checks it reproduces the committed rows.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hcdamp.expansion import diagnostics as dg
from hcdamp.expansion.expand import SEREP_REDUNDANCY
from hcdamp.validation.studies.expansion_stability import (MAC_BROKEN, MAC_GOOD, derive_thresholds, study_layouts,
                                                    threshold_study)

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def study():
    cases = xr.Dataset.from_dataframe(pd.read_csv(DATA / "threshold_cases.csv", index_col="case"))
    bases = xr.Dataset.from_dataframe(pd.read_csv(DATA / "threshold_serep.csv", index_col="basis"))
    for ds in (cases, bases):
        ds.attrs["n_sensors"] = 13
    return cases, bases, derive_thresholds(cases, bases)


def test_study_covers_twelve_layouts_structured_and_random(study):
    cases, bases, d = study
    names = set(cases["layout"].values)
    assert len(names) == 12 and {"default", "grid", "staggered", "ring"} <= names
    assert sum(n.startswith("random") for n in names) == 8
    assert d["n_cases"] == 48
    # the study has failures to separate: EMS breaks (MAC < 0.9) on several layouts
    assert (cases["ems_mac"].values < MAC_BROKEN).sum() >= 5


def test_ems_warning_flags_every_broken_expansion(study):
    """MIN_PINNED_GAP and MAX_NOISE_GAIN, re-applied through dg.ems_warning to the recorded diagnostics."""
    cases, _, d = study
    warned = np.array([bool(dg.ems_warning(g, gap)) for g, gap in zip(cases["noise_gain"].values, cases["gap"].values)])
    mac = cases["ems_mac"].values
    assert np.all(warned[mac < MAC_BROKEN])
    assert not np.any((mac < MAC_GOOD) & ~warned)  # even every MAC < 0.97 is warned
    # the gap threshold sits above every poor case's gap and leaves only good cases outside it
    assert d["gap_poor_max"] < dg.MIN_PINNED_GAP
    assert d["gap_good_min_mac"] >= MAC_GOOD
    # the noise gain threshold is not needed by the gap but never fires on a healthy case outside it
    assert dg.MAX_NOISE_GAIN < d["gain_needed"]
    assert d["gain_good_max"] < dg.MAX_NOISE_GAIN


def test_static_ratio_threshold_separates(study):
    _, _, d = study
    # every ratio up to the threshold's region gave MAC >= 0.99; the first poor static MAC lies above it
    assert d["static_safe_max_ratio"] <= dg.MAX_STATIC_RATIO < d["static_poor_min_ratio"]


def test_serep_condition_threshold_from_measured_bases(study):
    cases, bases, d = study
    # every basis with redundancy (fewer modes than sensors) within the limit is good ...
    nb, cond = bases["n_basis"].values, bases["condition"].values
    ok = (nb < 13) & (cond <= dg.MAX_SEREP_CONDITION)
    assert ok.sum() >= 100 and bases["min_mac"].values[ok].min() >= MAC_GOOD
    # ... including the larger ones (7-12 modes), where the limit is sharp ...
    assert (ok & (nb > 13 // SEREP_REDUNDANCY)).sum() >= 50
    # ... and the limit is below the smallest condition number that gave a poor basis (how sharp it is
    # comes from the combined study with 7-11 sensors and 5 % noise: tests/expansion/test_aliasing.py)
    assert dg.MAX_SEREP_CONDITION < d["cond_poor_min"] < 3 * dg.MAX_SEREP_CONDITION
    # auto (EMS where healthy, else SEREP) reached the acceptance level in every case
    assert d["auto_min_mac"] >= MAC_GOOD


@pytest.mark.slow
def test_study_reproduces_the_committed_default_layout(study):
    cases, bases, _ = study
    new, new_b = threshold_study({"default": study_layouts(0)["default"]}, mesh="56x52")
    old = cases.where(cases["layout"] == "default", drop=True)
    for v in ("ems_mac", "noise_gain", "gap", "static_mac", "auto_mac"):
        np.testing.assert_allclose(new[v].values, old[v].values, rtol=1e-4, err_msg=v)
    assert list(new["auto_method"].values) == list(old["auto_method"].values)
    old_b = bases.where(bases["layout"] == "default", drop=True)
    finite = old_b["condition"].values < 1e6  # rank-deficient bases: cond is rounding noise
    np.testing.assert_allclose(new_b["condition"].values[finite], old_b["condition"].values[finite], rtol=1e-4)
    np.testing.assert_allclose(new_b["min_mac"].values[finite], old_b["min_mac"].values[finite], atol=1e-4)
