"""The paper's tables and the default sensor layout load as structured data, checked against the paper."""

import numpy as np
import pytest

from hcdamp import data
from hcdamp.data.errors import InputError


def test_table1_sandwich_values_match_the_paper():
    p = data.load_plate()
    assert (p.length_m, p.width_m) == (1.4, 1.3)
    assert p.face_thickness_m == pytest.approx(0.25e-3)
    assert p.core_thickness_m == pytest.approx(25.4e-3)
    assert p.gxz_pa == pytest.approx(1.85e8) and p.gyz_pa == pytest.approx(0.89e8)
    # Table 1's mass: two faces + core over L x W, which docs/theory.md quotes as 4.032 kg.
    area = p.length_m * p.width_m
    mass = area * (2 * p.face_thickness_m * p.face_density_kg_m3 + p.core_thickness_m * p.core_density_kg_m3)
    assert mass == pytest.approx(4.032, abs=5e-4)


def test_plate_overrides_are_checked():
    assert data.load_plate(gxz_pa=1.7e8).gxz_pa == 1.7e8
    with pytest.raises(InputError, match="positive"):
        data.load_plate(face_thickness_m=-1e-4)
    with pytest.raises(InputError, match="unknown"):
        data.load_plate(thickness=1.0)


def test_table2_and_particle_mass_per_patch():
    acrylic = data.load_materials()["acrylic"]
    m = acrylic.density_kg_m3 * 4 / 3 * np.pi * acrylic.radius_m**3
    # Paper: 86400 particles per 250 x 250 mm patch weigh 427 g.
    assert 86400 * m == pytest.approx(0.427, rel=0.01)
    pair = data.load_contact_pair("aluminium", "acrylic")
    assert (pair.friction, pair.restitution) == (0.14, 0.70)
    with pytest.raises(InputError):
        data.load_contact_pair("steel", "acrylic")


def test_table3_table4_table5_shapes_and_values():
    t3 = data.load_bare_modes()
    assert t3.frequency.values.tolist() == [162.7, 541.4, 601.3, 884.5]
    assert t3.attrs["other_modes_damping_ratio"] == 0.015
    t4 = data.load_ansys_modes()
    assert t4.sizes["mode"] == 10 and t4.frequency.values[-1] == 907.8
    assert t4.label.values[-1] == "(3,3)"
    t5 = data.load_damping_table()
    assert t5.exp.sel(fill_fraction=0.75).values.tolist() == [0.0426, 0.0241, 0.0212, 0.0178]
    assert np.isnan(t5.exp.sel(fill_fraction=0.639)).all()
    # Table 5's 0% row is Table 3.
    np.testing.assert_array_equal(t5.exp.sel(fill_fraction=0.0).values, t3.damping_ratio.values)


def test_default_sensors_follow_design_layout():
    s = data.load_sensors()
    assert s.sizes["channel"] == 13
    assert float(s.x.sel(channel="2Z")) == pytest.approx(1.4 / 3)
    assert float(s.y.sel(channel="10Z")) == pytest.approx(1.3 / 3)
    assert "assumption" in s.attrs


@pytest.mark.parametrize(
    "text, match",
    [
        ("name,x\n1Z,0\n", "header"),
        ("name,x,y\n1Z,0,abc\n", "numbers"),
        ("name,x,y\n1Z,0,0\n1Z,0.1,0\n", "duplicate"),
        ("name,x,y\n", "no sensors"),
        ("name,x,y\n1Z,nan,0\n", "finite"),
    ],
)
def test_bad_sensor_tables_are_rejected(text, match):
    with pytest.raises(InputError, match=match):
        data.read_sensors_csv(text)
