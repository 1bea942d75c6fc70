"""n_rep = 'auto': the representative cells sample the excited modes like the patch's full set of cells."""

from dataclasses import replace

import numpy as np
import pytest

from hcdamp.dem.coupling.modal import modal_plate, point_rows
from hcdamp.dem.coupling.scene import load_scene
from hcdamp.dem.coupling.transient import auto_n_rep, excited_mode_rows, patch_cells, representative_points, sampling_error


@pytest.fixture(scope="module")
def paper():
    """The paper's scene (sweep 10-1000 Hz) and its modal plate, built once."""
    scene = load_scene()
    plate, modes = modal_plate(scene)
    return scene, plate, modes


def _auto(paper, target, **excitation):
    scene, plate, modes = paper
    s = replace(scene, target_accuracy=target)
    if excitation:
        s = replace(s, excitation=replace(s.excitation, **excitation))
    return auto_n_rep(s, s.patches[0], plate, modes)


def test_excited_modes_are_the_papers_four(paper):
    # A uniform base motion drives only the modes symmetric about both plate axes: Table 3's four.
    _, m = excited_mode_rows(*paper)
    assert [str(v) for v in m.label.values] == ["(1,1)", "(3,1)", "(1,3)", "(3,3)"]


def test_auto_meets_its_target_on_the_scene_modes(paper):
    scene, plate, _ = paper
    _, m = excited_mode_rows(*paper)
    patch = scene.patches[0]
    xc, yc = patch_cells(patch)
    assert xc.size == 2401  # 49 x 49 ~ the paper's 2400 cells of 5.1 mm
    full = point_rows(plate, m, xc, yc)[:, 0, :]
    counts, err = sampling_error(plate, m, patch)
    for target in (0.3, 0.1, 0.05):
        n = _auto(paper, target)
        # independent of sampling_error: the layout L2 uses against the cell centres
        x, y = representative_points(patch, n)
        pts = point_rows(plate, m, x, y)[:, 0, :]
        e2 = np.abs(np.mean(pts**2, 0) / np.mean(full**2, 0) - 1)
        e1 = np.abs(np.mean(pts, 0) - np.mean(full, 0)) / np.sqrt(np.mean(full**2, 0))
        assert np.all(e2 <= target) and np.all(e1 <= target), (target, n, e2, e1)
        # every larger candidate meets it too, and the one just below does not
        assert np.all(err[counts >= n].max(axis=1) <= target)
        assert n == counts[0] or err[counts < n][-1].max() > target


def test_stricter_target_gives_more_cells(paper):
    n = [_auto(paper, t) for t in (0.3, 0.1, 0.03)]
    assert n[0] < n[1] < n[2] < 2400, n


@pytest.mark.parametrize("target", [0.05, 0.01])
def test_one_mode_band_needs_fewer_cells_than_the_full_sweep(paper, target):
    # Mode (1,1) alone (a sweep around it) is nearly flat over the patch: far fewer cells suffice.
    assert _auto(paper, target, f0_hz=140.0, f1_hz=180.0) <= _auto(paper, target) / 2


def test_midpoint_layout_samples_the_four_modes_within_2_percent_from_16_cells(paper):
    """The grid layout's phi^2 error on (1,1), (3,1), (1,3), (3,3), measured against the 2401 cell centres: at
    most 2% from 16 cells, 1.3% for the near-square grids from 24 (an R2 sequence still had 9% at 100)."""
    scene, plate, _ = paper
    _, m = excited_mode_rows(*paper)
    counts, err = sampling_error(plate, m, scene.patches[0], 400)
    assert err[counts == 16].max() < 0.02
    assert err[(counts >= 24) & (counts <= 400)].max() < 0.013


def test_unreachable_target_warns_and_simulates_every_cell(paper):
    with pytest.warns(UserWarning, match="simulating every cell"):
        assert _auto(paper, 1e-4) == 2400
