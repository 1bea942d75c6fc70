"""Sandwich section (docs/theory.md reference numbers) and the structured mesh."""

import numpy as np
import pytest

from hcdamp.data import load_plate
from hcdamp.data.errors import InputError
from hcdamp.dem.plate import build_plate, parse_mesh_spec, rectangular_mesh, sandwich_section


def test_section_matches_design_reference():
    s = sandwich_section()
    # docs/theory.md: D = 6645 N m, plate mass 4.032 kg from Table 1 (1.4 x 1.3 m)
    assert s.bending_stiffness == pytest.approx(6645.0, abs=1.0)
    assert s.mass_per_area * 1.4 * 1.3 == pytest.approx(4.032, abs=5e-4)
    # shear factor 1 on G d^2 / t_c, d = 25.65 mm
    assert s.shear_stiffness_x == pytest.approx(1.85e8 * 0.02565**2 / 0.0254, rel=1e-12)
    assert s.shear_stiffness_y / s.shear_stiffness_x == pytest.approx(0.89 / 1.85, rel=1e-12)


def test_rotary_inertia_is_faces_at_half_depth_plus_core():
    s = sandwich_section()
    # faces dominate: 2 rho_f t_f (d/2)^2 to within the small own-thickness and core terms
    faces = 2 * 2800 * 0.25e-3 * (0.02565 / 2) ** 2
    assert faces < s.rotary_inertia < faces * 1.2


@pytest.mark.parametrize("field", ["face_thickness_m", "core_thickness_m", "gxz_pa", "core_density_kg_m3"])
def test_negative_property_is_input_error(field):
    with pytest.raises(InputError, match=field):
        build_plate(load_plate(**{field: -1.0}), mesh="4x4")


def test_mesh_spec_parsing():
    assert parse_mesh_spec("56x52") == (56, 52)
    assert parse_mesh_spec(" 8X6 ") == (8, 6)
    assert parse_mesh_spec((10, 12)) == (10, 12)


BAD_SPECS = ["56", "5y3", "56x", "x52", "-3x4", "1x5", "0x0", "2.5x3", (2.5, 3), (4,), "abc", None]


@pytest.mark.parametrize("spec", BAD_SPECS)
def test_bad_mesh_spec_is_input_error(spec):
    with pytest.raises(InputError):
        parse_mesh_spec(spec)


def test_mesh_geometry_and_numbering():
    m = rectangular_mesh(1.4, 1.3, 7, 5)
    assert m.n_nodes == 8 * 6 and m.n_elements == 35
    np.testing.assert_allclose(m.nodes[0], [-0.7, -0.65])
    np.testing.assert_allclose(m.nodes[-1], [0.7, 0.65])
    # counter-clockwise corners: positive signed area of every element
    xy = m.nodes[m.elements]
    area = 0.5 * np.sum(xy[:, :, 0] * np.roll(xy[:, :, 1], -1, 1) - np.roll(xy[:, :, 0], -1, 1) * xy[:, :, 1], axis=1)
    np.testing.assert_allclose(area, 1.4 * 1.3 / 35)
    assert m.boundary_nodes().size == 2 * (8 + 6) - 4


def test_locate_off_plate_is_input_error():
    m = rectangular_mesh(1.4, 1.3, 4, 4)
    e, xi, eta = m.locate([0.7, -0.7], [0.65, -0.65])  # corners are on the plate
    assert np.all(np.abs(xi) <= 1) and np.all(np.abs(eta) <= 1)
    for x, y in [(0.71, 0.0), (0.0, -0.66), (np.nan, 0.0)]:
        with pytest.raises(InputError, match="off the"):
            m.locate(x, y)
