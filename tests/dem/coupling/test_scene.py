"""Scene files: the paper's default, and one clear InputError per impossible scene."""

import copy

import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.scene import load_scene, particles_per_cell, scene_from_dict
from hcdamp.dem.coupling.transient import resolve_n_rep

BASE = {
    "plate": {"mesh": "14x13"},
    "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75, "n_rep": 4}],
    "excitation": {"kind": "linear-sweep", "f0_hz": 100.0, "f1_hz": 300.0, "duration_s": 1.0},
}


def _scene(**changes):
    d = copy.deepcopy(BASE)
    for path, value in changes.items():
        table, _, key = path.partition("__")
        if key:
            d.setdefault(table, {})[key] = value
        else:
            d[table] = value
    return scene_from_dict(d)


def test_paper_scene_counts_the_paper_mass():
    s = load_scene()
    p = s.patches[0]
    assert p.particles_per_cell == 27
    # paper: 86400 particles = 427 g per 2400-cell patch at 100%
    assert s.with_fill(1.0).particle_mass_kg(s.with_fill(1.0).patches[0]) == pytest.approx(0.427, rel=2e-3)
    assert p.cells / resolve_n_rep(s)[0] == pytest.approx(24.0)  # the paper's n_rep = 100 of 2400 cells
    assert s.steps_per_sample * s.dt == pytest.approx(1 / 12800, rel=1e-12)
    assert s.dt <= 1e-6
    assert s.max_mode_hz == 2000.0
    assert s.excitation.duration_s == pytest.approx(99.0)


def test_fill_counts_follow_round_36F():
    assert [particles_per_cell(f) for f in (0.5, 0.639, 0.75, 0.861, 0.944, 1.0)] == [18, 23, 27, 31, 34, 36]


def test_auto_n_rep_resolves_once_from_the_modal_sampling():
    # 14x13 mesh, sweep to 300 Hz: only mode (1,1) is excited; its phi^2 mean is within 20% from the
    # centre cell alone (the mode is flat over the patch), so 'auto' at 0.2 needs a single cell.
    s = _scene(patch=[{"centre_m": [0, 0], "n_rep": "auto"}], particles={"target_accuracy": 0.2})
    assert s.patches[0].n_rep == "auto"  # the scene itself resolves nothing
    (n,) = resolve_n_rep(s)
    assert n == 1 and s.patches[0].cells / n == 2400


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"patch": [{"centre_m": [0.6, 0.0]}]}, "reaches off"),
        ({"patch": [{"centre_m": [0.0, 0.0]}, {"centre_m": [0.2, 0.1]}]}, "overlaps"),
        ({"patch": [{"centre_m": [0.0, 0.0], "fill": 75}]}, "fill fraction"),
        ({"patch": [{"centre_m": [0.0, 0.0], "n_rep": 5000}]}, "n_rep"),
        ({"patch": [{"centre_m": [0.0, 0.0], "material": "aluminium"}]}, "not a particle material"),
        ({"modes__max_frequency_hz": 400.0}, "retained modes"),
        ({"particles__dt_s": 0.97e-6}, "integer number"),
        ({"particles__dt_s": 1.0 / (12800 * 50)}, "unstable"),
        ({"excitation": {"kind": "chirp"}}, "excitation.kind"),
        ({"excitation": {"kind": "stepped-sine", "frequencies_hz": [100.0]}}, "dwell_s"),
        ({"particles__contact": "hertz"}, "particles.contact"),
        ({"plate__mesh": "1x1"}, "at least 2"),
        ({"excitation": {"f0_hz": 10.0, "f1_hz": 7000.0, "duration_s": 1.0}}, "Nyquist"),
        ({"typo": {}}, "unknown key"),
        ({"particles__run_in_cycles": -1}, "run_in_cycles"),
        ({"particles__run_in_cycles": 10.5}, "run_in_cycles"),
    ],
)
def test_invalid_scenes_fail_with_one_sentence(changes, message):
    with pytest.raises(InputError, match=message) as info:
        _scene(**changes)
    assert "\n" not in str(info.value)


def test_bare_plate_auto_step_is_eight_per_sample():
    s = _scene(patch=[])
    assert s.steps_per_sample == 8


def test_run_in_is_part_of_the_scene_identity():
    """Cached runs and checkpoints of beds run in differently are not reused."""
    default = _scene()
    assert default.run_in_cycles == 160
    assert _scene(particles__run_in_cycles=0).identity() != default.identity()
