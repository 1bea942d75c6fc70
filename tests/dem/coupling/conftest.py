"""Fixtures of the L1 surrogate tests: a tiny map built by the cell engine, small scenes."""

from dataclasses import replace

import numpy as np
import pytest

from hcdamp.dem.coupling import surrogate
from hcdamp.dem.coupling.scene import scene_from_dict

#: A tiny grid: enough to see a resting bed (0.5 g) and flying beds (3, 10 g) at two frequencies.
TINY_GRID = surrogate.MapGrid(accel_g=(0.5, 3.0, 10.0), frequency_hz=(125.0, 500.0), cells=2, cycles=4,
                              blocks=2, rest_cycles=2, discard_cycles=2, run_in_cycles=20)


@pytest.fixture(scope="session")
def tiny_map(rng_seed):
    """Describing function of 27 acrylic spheres (75%) on :data:`TINY_GRID` (a few seconds)."""
    return surrogate.build_map(0.75, grid=replace(TINY_GRID, seed=rng_seed(0)), workers=1)


def small_scene_dict(fill=0.75, mesh="12x12", f0=100.0, f1=300.0):
    """A coarse-mesh scene with one centre patch and a short band (fast modes, few lines)."""
    return {
        "plate": {"mesh": mesh},
        "patch": [{"centre_m": [0.0, 0.0], "fill": fill}],
        "excitation": {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": f0, "f1_hz": f1, "rate_hz_per_s": 10.0},
        "modes": {"max_frequency_hz": 1500.0},
        "particles": {"dt_s": 1.0 / (12800 * 79)},  # the DEM step of a treated scene, also for fill 0
    }


@pytest.fixture(scope="session")
def small_scene():
    return scene_from_dict(small_scene_dict())


def _rows(plate, modes, scene, n_side=4):
    from hcdamp.dem.coupling import harmonic
    from hcdamp.dem.coupling.modal import point_rows, sensor_rows

    pts = harmonic.patch_points(scene.patches, n_side)
    phi_p = point_rows(plate, modes, pts.x.values, pts.y.values)[:, 0, :]
    phi_s = sensor_rows(plate, modes, scene.sensor_table())
    return pts, phi_p, phi_s


@pytest.fixture(scope="session")
def rows():
    """``rows(plate, modes, scene, n_side=4)``: the patch points and the modal rows at them and at the sensors."""
    return _rows


@pytest.fixture(scope="session")
def small_plate(small_scene):
    from hcdamp.dem.coupling.modal import modal_plate

    return modal_plate(small_scene)


def _synthetic_map(fill=0.75, accel_max=30.0):
    """A smooth analytic describing function (bed at rest below 1 g, floating above)."""
    acc = np.geomspace(0.3, accel_max, 12)
    mu = np.where(acc < 1, 1.0, acc**-1.5)[:, None] * np.ones((1, 2))
    kappa = np.where(acc < 1, 0.0, 0.6 * np.exp(-np.log(acc / 2.0) ** 2) + 0.1 / acc)[:, None] * np.ones((1, 2))
    ds = surrogate.rigid_map(fill, accel_g=tuple(acc), frequency_hz=(100.0, 1000.0))
    ds["mass_ratio"] = (("accel", "frequency"), mu)
    ds["damping_ratio"] = (("accel", "frequency"), kappa)
    ds["mass_ratio_ci"] = (("accel", "frequency", "bound"), np.stack([mu * 0.9, mu * 1.1], -1))
    ds["damping_ratio_ci"] = (("accel", "frequency", "bound"), np.stack([kappa * 0.9, kappa * 1.1], -1))
    return ds


@pytest.fixture(scope="session")
def synthetic_map():
    """Factory of smooth analytic maps: ``synthetic_map(fill=0.75, accel_max=30.0)``."""
    return _synthetic_map


@pytest.fixture(scope="session")
def small_scene_factory():
    from hcdamp.dem.coupling.scene import scene_from_dict

    return lambda **kw: scene_from_dict(small_scene_dict(**kw))
