"""Peer agreement of the cell DEM with LIGGGHTS 3.8 on the same scene (slow).

Scene (/work/shared/peers/liggghts): closed cells of 36 acrylic spheres, Hertz-Tsuji +
Mindlin history, 160 Hz, dt = 1 us, power = mean of F_z v_wall.  LIGGGHTS on this machine:
5 g, 32 cells x 1 s (``cells32`` scene): 44.9 uW per cell (95% 43.4-46.4); 8 cells x 0.5 s:
50.3 +/- 2.6; single cells over 1 s scatter (42.8 +/- 3.5 in the deck's README, 46.9 +/- 3.6
in our run): the per-cycle power is period-2 correlated and drifts between regimes, so a
few cell-seconds are not enough (4 of our cells x 0.5 s gave 41.2 uW, 16 cells 48.1 and 50.2
with two seeds; BENCHMARKS.md, DEM).  2 g (regular regime): 21.0 +/- 0.2 uW.
"""

import pytest

from dem.particles.response import cell_response


@pytest.mark.slow
@pytest.mark.parametrize("accel_g, liggghts_uw, cells", [(5.0, 44.9, 16), (2.0, 21.0, 4)])
def test_power_matches_liggghts_within_15_percent(accel_g, liggghts_uw, cells):
    ds = cell_response(1.0, 160, accel_g, duration_s=0.5, cells=cells, contact="mindlin")
    assert ds.attrs["cycles"] * ds.attrs["cells"] == 80 * cells
    assert float(ds.power_w) * 1e6 == pytest.approx(liggghts_uw, rel=0.15)
    # the interval is honest: it brackets the estimate and is narrower than the tolerance
    lo, hi = ds.power_ci_w.values * 1e6
    assert lo < float(ds.power_w) * 1e6 < hi and hi - lo < 0.3 * liggghts_uw
