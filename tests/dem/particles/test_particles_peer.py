"""Peer agreement of the cell DEM with LIGGGHTS 3.8 on the same scene (slow).

Scene: closed hexagonal cells (inscribed diameter 4.76 mm, height 25.4 mm) of 36 acrylic
spheres (r = 1 mm), Hertz with Tsuji-type damping from e = 0.70 and a Mindlin history
tangential spring with Coulomb cap (mu 0.096 particle-particle, 0.14 particle-wall), the cell
vibrated as z = A sin(2 pi 160 t) after settling, dt = 1 us, power = mean of F_z v_wall over
1 s after 5 warm-up cycles; the LIGGGHTS input is in ``tests/bench/liggghts/``.

References (per cell, 1 s): LIGGGHTS run on 32 separate cells in one run, 44.9 uW at 5 g
(95 % t-interval 43.4-46.4 over 20 blocks of 8 cycles: s.e. 0.72); the LIGGGHTS deck's own
single-cell figure, 42.8 +/- 3.5 uW (s.e.); 2 g (a regular regime): 21.0 +/- 0.2 uW.  Yade
gives 47.6 and an independent implementation 38.2 uW at 5 g: implementations of the same
contact law span 38-48 uW (+/- 12 % about their mean), which is why the acceptance is
+/- 15 % of LIGGGHTS and not a statistical tolerance.

At 5 g the power of one cell is chaotic (per-cycle CV 0.9, period-2 correlated, drifting
between regimes; one cell-second has s.d. ~16 %), so no single trajectory can be compared:
the statistic is the mean over independent packings (cells), its standard error from the
spread of the per-cell means, and the test asserts that the 99 % interval of the difference
to the reference (both standard errors combined) reaches into the +/- 15 % band.  The
precision check makes sure the statistic has enough cells to mean something.
"""

import numpy as np
import pytest
from scipy import stats

from hcdamp.dem.particles.response import cell_response

#: Two-sided 99 % normal quantile of the combined difference.
Z_99 = 2.576


def _per_cell_mean_se(ds):
    """Mean power per cell and its standard error over the independent cells, uW."""
    per_cell = ds.cycle_power_w.mean("cycle").values * 1e6
    return float(per_cell.mean()), float(per_cell.std(ddof=1) / np.sqrt(per_cell.size))


def _check_against(power_uw, se_uw, ref_uw, ref_se_uw):
    gap = abs(power_uw - ref_uw) - Z_99 * np.hypot(se_uw, ref_se_uw)
    assert gap < 0.15 * ref_uw, (f"{power_uw:.1f} +/- {se_uw:.1f} uW against {ref_uw} +/- {ref_se_uw} uW: "
                                 f"outside +/- 15 % by more than the 99 % combined interval")


@pytest.mark.slow
@pytest.mark.long
@pytest.mark.parametrize("accel_g, references, cells", [
    (5.0, ((44.9, 0.72), (42.8, 3.5)), 16),
    (2.0, ((21.0, 0.2),), 4),
], ids=["5g", "2g"])
def test_power_matches_liggghts_within_15_percent(accel_g, references, cells, rng_seed):
    ds = cell_response(1.0, 160, accel_g, duration_s=1.0, cells=cells, contact="mindlin", seed=rng_seed(0))
    assert ds.attrs["cycles"] == 160 and ds.attrs["cells"] == cells
    power, se = _per_cell_mean_se(ds)
    print(f"{accel_g} g, {cells} cells x 1 s: {power:.2f} +/- {se:.2f} uW (s.e. over cells)")  # shown by -rP
    assert power == pytest.approx(float(ds.power_w) * 1e6, rel=1e-9)  # the same mean, over cells and cycles
    # enough cells: the 95 % half-width over cells is below the 15 % acceptance band
    half = stats.t.ppf(0.975, cells - 1) * se
    assert half < 0.15 * references[0][0], f"95 % half-width {half:.1f} uW: too few cells for the comparison"
    for ref, ref_se in references:
        _check_against(power, se, ref, ref_se)
    # the library's own interval (batch means) brackets its estimate
    lo, hi = ds.power_ci_w.values * 1e6
    assert lo < power < hi
