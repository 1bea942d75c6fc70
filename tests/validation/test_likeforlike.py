"""``hcdamp.validation.likeforlike.compare``: a mode without an identification spread says why, in the report."""

import warnings

import numpy as np
import pytest


@pytest.fixture(scope="module")
def bare_l0():
    """A bare 10x10 plate's L0 FRFs over 100-1100 Hz and its excited modes (linear: the damping is known)."""
    from hcdamp.dem.coupling.scene import scene_from_dict
    from hcdamp.validation.simulate import run_fidelity

    scene = scene_from_dict({"plate": {"mesh": "10x10"}, "patch": [{"centre_m": [0.0, 0.0], "fill": 0.0}],
                             "excitation": {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": 100.0,
                                            "f1_hz": 1100.0, "duration_s": 1.0}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 10x10 to 1100 Hz: not every Table 3 label is retained
        modes, frf, _ = run_fidelity(scene, "L0", progress=False)
    return modes, frf


def test_a_mode_without_a_spread_carries_the_reason_into_table_and_json(bare_l0):
    from hcdamp.validation.likeforlike import compare
    from hcdamp.validation.report import likeforlike_json
    from hcdamp.validation.report.tables import format_likeforlike

    modes, frf = bare_l0
    labels = [m["label"] for m in modes]
    hz = np.array([m["frequency_hz"] for m in modes])
    zeta = np.array([m["damping_ratio"] for m in modes])
    test_hz = hz.copy()
    test_hz[-1] = 5000.0  # the test "expects" its last mode far outside the FRF: no estimator can give it
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = compare(frf, frf, frf, labels, hz, test_hz, hz, zeta, linearised=zeta, n_bootstrap=1)
    rows = {r["label"]: r for r in likeforlike_json(ds)}
    headers, table = format_likeforlike(ds)
    failed = {row[0][0]: row[headers.index("failed")][0] for row in table}
    for k, label in enumerate(labels[:-1]):  # linear FRF, both sides the same: every estimator, a small spread
        for side in ("test", "model"):
            r = rows[label][side]
            for e in ("half-power", "circle", "lscf"):
                assert r["damping_by_estimator"][e] == pytest.approx(zeta[k], rel=0.03), (label, side, e)
            assert r["identification_spread_relative"] < 0.05
            assert "identification_spread_reason" not in r
        assert "spread" not in failed[label]
    last = rows[labels[-1]]["test"]
    assert last["identification_spread"] is None
    assert last["identification_spread_reason"] == "0 finite estimate(s); a spread needs two"
    assert "test spread: 0 finite estimate(s); a spread needs two" in failed[labels[-1]]
    assert "identification_spread_reason" not in rows[labels[-1]]["model"]
