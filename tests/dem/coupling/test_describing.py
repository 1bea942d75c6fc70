"""Interpolation of describing functions: exact at the grid, consistent slope, held outside."""

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.surrogate import DescribingFunction, rigid_map


def test_exact_at_grid_points(synthetic_map):
    ds = synthetic_map()
    fn = DescribingFunction(ds)
    a, f = np.meshgrid(ds.accel.values, ds.frequency.values, indexing="ij")
    value, _ = fn.dynamic_mass_ratio(a, f)
    np.testing.assert_allclose(value.real, ds.mass_ratio.values, atol=1e-12)
    np.testing.assert_allclose(-value.imag, ds.damping_ratio.values, atol=1e-12)


def test_slope_matches_finite_difference(synthetic_map):
    fn = DescribingFunction(synthetic_map())
    a = np.array([1.3, 2.5, 4.1, 9.0])
    f = np.full_like(a, 300.0)
    _, d = fn.dynamic_mass_ratio(a, f)
    h = 1e-6 * a
    fd = (fn.dynamic_mass_ratio(a + h, f)[0] - fn.dynamic_mass_ratio(a - h, f)[0]) / (2 * h)
    np.testing.assert_allclose(d, fd, rtol=1e-5)


def test_held_outside_the_grid_with_zero_slope(synthetic_map):
    ds = synthetic_map(accel_max=10.0)
    fn = DescribingFunction(ds)
    v, d = fn.dynamic_mass_ratio(np.array([50.0, 0.01]), np.array([5000.0, 10.0]))
    np.testing.assert_allclose(v[0].real, ds.mass_ratio.values[-1, -1])
    np.testing.assert_allclose(v[1].real, ds.mass_ratio.values[0, 0])
    np.testing.assert_array_equal(d, 0.0)


def test_rigid_map_is_the_particle_mass():
    fn = DescribingFunction(rigid_map(0.75))
    v, _ = fn.dynamic_mass_ratio(np.geomspace(0.2, 50, 7), 300.0)
    np.testing.assert_allclose(v, 1.0)
    assert fn.mass_kg == pytest.approx(27 * 1180 * 4 / 3 * np.pi * 1e-9, rel=1e-12)


def test_bound_choice_is_checked(synthetic_map):
    lo = DescribingFunction(synthetic_map(), bound="lo").dynamic_mass_ratio(3.0, 300.0)[0]
    hi = DescribingFunction(synthetic_map(), bound="hi").dynamic_mass_ratio(3.0, 300.0)[0]
    assert -lo.imag < -hi.imag
    with pytest.raises(InputError):
        DescribingFunction(synthetic_map(), bound="median")
