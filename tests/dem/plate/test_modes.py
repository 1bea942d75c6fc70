"""Modes: analytic simply supported Mindlin plate, convergence, Table 4, participation, labels."""

import numpy as np
import pytest

from hcdamp.data import load_ansys_modes, load_plate
from hcdamp.data.errors import InputError
from hcdamp.dem.plate import build_plate, sandwich_section, solve_modes
from hcdamp.dem.plate.modes import PURITY_WARNING, half_wave_labels


def navier_mindlin(section, length, width, m, n):
    """Exact (m,n) flexural frequency (Hz) of a hard simply supported Mindlin plate with
    orthotropic shear: the 3x3 problem for w = W s s, psi_x = A c s, psi_y = B s c."""
    D, nu = section.bending_stiffness, section.poisson
    Sx, Sy = section.shear_stiffness_x, section.shear_stiffness_y
    a, b = m * np.pi / length, n * np.pi / width
    K = np.array(
        [
            [Sx * a**2 + Sy * b**2, -Sx * a, -Sy * b],
            [-Sx * a, D * (a**2 + (1 - nu) / 2 * b**2) + Sx, D * (1 + nu) / 2 * a * b],
            [-Sy * b, D * (1 + nu) / 2 * a * b, D * (b**2 + (1 - nu) / 2 * a**2) + Sy],
        ]
    )
    Minv = np.diag(1 / np.sqrt([section.mass_per_area, section.rotary_inertia, section.rotary_inertia]))
    return np.sqrt(np.linalg.eigvalsh(Minv @ K @ Minv)[0]) / (2 * np.pi)


def _ss_errors(props, mesh, count=8):
    """Relative errors of the FE simply supported plate (edge springs 0) against Navier, paired by label."""
    ds = solve_modes(build_plate(props, mesh=mesh, edge_rotational_stiffness=0.0), count=count)
    s = sandwich_section(props)
    exact = np.array([navier_mindlin(s, props.length_m, props.width_m, m, n) for m, n in zip(ds.m.values, ds.n.values)])
    # the labels must also be the analytic ordering of the lowest modes
    pairs = sorted(
        ((navier_mindlin(s, props.length_m, props.width_m, m, n), (m, n)) for m in range(1, 8) for n in range(1, 8))
    )[:count]
    assert [p[1] for p in pairs] == list(zip(ds.m.values.tolist(), ds.n.values.tolist()))
    return ds.frequency.values / exact - 1


@pytest.mark.parametrize("orthotropic", [False, True])
def test_simply_supported_mindlin_plate_against_navier(orthotropic):
    props = load_plate() if orthotropic else load_plate(gyz_pa=1.85e8)  # isotropic core shear when equal
    err = _ss_errors(props, "28x26")
    assert np.abs(err).max() < 0.015
    assert np.all(err > 0)  # consistent mass and a conforming-in-w element: bounds from above


def test_convergence_under_refinement_is_second_order():
    props = load_plate(gyz_pa=1.85e8)
    e1 = np.abs(_ss_errors(props, "14x13", count=4))
    e2 = np.abs(_ss_errors(props, "28x26", count=4))
    ratio = e1 / e2
    assert np.all((ratio > 3.0) & (ratio < 5.0)), ratio  # O(h^2): error / 4 when h / 2


def test_mass_and_table4_frequencies(plate56, modes56):
    """Acceptance: mass within 1.5% of the paper's 4.004 kg; Table 4 within 3%, paired by label."""
    assert plate56.total_mass == pytest.approx(4.004, rel=0.015)
    assert modes56.attrs["mass_kg"] == pytest.approx(4.032, rel=1e-3)  # Table 1 (docs/theory.md)
    ansys = load_ansys_modes()
    ours = dict(zip(modes56.label.values, modes56.frequency.values))
    assert "(1,4)" in ours and "(1,4)" not in set(ansys.label.values)  # docs/theory.md: no ANSYS counterpart
    for label, f_ansys in zip(ansys.label.values, ansys.frequency.values):
        assert ours[label] == pytest.approx(f_ansys, rel=0.03), label


def test_fundamental_close_to_converged_reference(modes56):
    assert modes56.frequency.values[0] == pytest.approx(165.6, rel=0.003)  # docs/theory.md converged f1


def test_participation_of_edge_base_excitation(plate56, modes56):
    frac = dict(zip(modes56.label.values, modes56.effective_mass_fraction.values))
    for label, design in {"(1,1)": 0.50, "(3,1)": 0.084, "(1,3)": 0.111, "(3,3)": 0.011}.items():
        assert frac[label] == pytest.approx(design, rel=0.05), label
    for label, value in frac.items():
        if label not in {"(1,1)", "(3,1)", "(1,3)", "(3,3)"}:
            assert value < 1e-12, label  # modes antisymmetric about a centre line are not excited


def test_shapes_mass_normalised(plate56, modes56):
    phi = modes56.shape.values.T
    np.testing.assert_allclose(phi.T @ (plate56.fe.M @ phi), np.eye(phi.shape[1]), atol=1e-9)
    lam = (2 * np.pi * modes56.frequency.values) ** 2
    np.testing.assert_allclose(np.diag(phi.T @ (plate56.fe.K @ phi)), lam, rtol=1e-8)
    assert set(modes56.component.values) == {"UZ", "ROTX", "ROTY"}


def test_mixed_shape_gets_low_label_purity(small_plate):
    """Where labelling breaks: an equal mix of two patterns is flagged, not silently labelled."""
    ds = solve_modes(small_plate, count=4)
    phi = ds.shape.values.T
    m, n, purity = half_wave_labels(small_plate, phi)
    assert np.all(purity > 0.8)
    mixed = phi[:, [1]] + phi[:, [2]] * np.abs(phi[:, 1]).max() / np.abs(phi[:, 2]).max()
    _, _, p = half_wave_labels(small_plate, mixed)
    assert p[0] < PURITY_WARNING + 0.05


def test_bad_mode_count_is_input_error(small_plate):
    for count in (0, -3, 10**6, 2.5):
        with pytest.raises(InputError, match="mode count"):
            solve_modes(small_plate, count=count)


@pytest.mark.slow
def test_default_mesh_meets_acceptance_and_is_converged_to_0p3_percent():
    """The default mesh: Table 4 within 3% by label, and the first 12 frequencies within 0.3%
    of the Richardson extrapolation (O(h^2)) from the 84x78 and default meshes."""
    from hcdamp.dem.plate import DEFAULT_MESH, parse_mesh_spec

    fine = solve_modes(build_plate(), count=12)
    coarse = solve_modes(build_plate(mesh="84x78"), count=12)
    assert list(fine.label.values) == list(coarse.label.values)
    r = (84 / parse_mesh_spec(DEFAULT_MESH)[0]) ** 2
    f0 = (fine.frequency.values - r * coarse.frequency.values) / (1 - r)
    assert np.all(fine.frequency.values / f0 - 1 < 0.003)
    ours = dict(zip(fine.label.values, fine.frequency.values))
    ansys = load_ansys_modes()
    for label, f_ansys in zip(ansys.label.values, ansys.frequency.values):
        assert ours[label] == pytest.approx(f_ansys, rel=0.03), label


def test_unresolved_modes_warn_about_their_labels():
    """Where labelling breaks: modes a 3x3 mesh cannot resolve are flagged with a warning."""
    with pytest.warns(UserWarning, match="not a clean half-wave pattern"):
        solve_modes(build_plate(mesh="3x3"), count=8)


def test_edge_springs_span_simple_support_to_clamp():
    """k_r = 0 is the hard simple support, k_r -> inf the clamp; frequencies rise monotonically between."""
    f = {}
    for kr in (0.0, 1e4, 1e6, 1e10, None):
        f[kr] = solve_modes(build_plate(mesh="14x13", edge_rotational_stiffness=kr), count=3).frequency.values
    assert np.all(f[0.0] < f[1e4]) and np.all(f[1e4] < f[1e6]) and np.all(f[1e6] < f[1e10])
    np.testing.assert_allclose(f[1e10], f[None], rtol=2e-4)
    s = sandwich_section()
    assert f[0.0][0] == pytest.approx(navier_mindlin(s, 1.4, 1.3, 1, 1), rel=0.02)
