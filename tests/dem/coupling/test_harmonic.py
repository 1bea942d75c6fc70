"""Harmonic balance (L1): the rigid-particle limit is the linear added-mass plate, solutions are
fixed points of the describing functions, failures are loud."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from hcdamp.data.errors import InputError
from hcdamp.dem.coupling import harmonic
from hcdamp.dem.coupling.scene import G
from hcdamp.dem.coupling.surrogate import DescribingFunction, rigid_map
from hcdamp.dem.plate import point_operator

F = np.arange(100.0, 300.01, 0.5)


def _direct(modes, phi_p, phi_s, D, f, accel_g=0.5):
    """Modal-space solve of (H - w^2 Phi_P^T D Phi_P) Q = -(Gamma + Phi_P^T D 1) A_b, one frequency at a time."""
    Om = 2 * np.pi * modes.frequency.values
    z = modes.damping_ratio.values
    gam = modes.participation.values
    Ab = accel_g * G
    out = []
    for k, fk in enumerate(f):
        w = 2 * np.pi * fk
        A = np.diag(Om**2 - w**2 + 2j * z * Om * w) - w**2 * phi_p.T @ (D[k][:, None] * phi_p)
        Q = np.linalg.solve(A, -(gam + phi_p.T @ D[k]) * Ab)
        out.append((Ab - w**2 * phi_p @ Q, Ab - w**2 * phi_s @ Q))
    return [np.array(x) for x in zip(*out)]


def test_rigid_particles_equal_the_linear_added_mass_plate(small_scene, small_plate, rows):
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, [rigid_map(0.75)], F)
    D = np.broadcast_to(pts.particle_mass_kg.values, (F.size, pts.sizes["point"]))
    a_p, a_s = _direct(modes, phi_p, phi_s, D, F)
    np.testing.assert_allclose(sol.frf.values[:, :, 0], a_s / (0.5 * G), rtol=1e-8)
    np.testing.assert_allclose(sol.cell_accel.values, np.abs(a_p) / G, rtol=1e-8)
    assert sol.converged.all()


def test_rigid_frequency_matches_the_fe_plate_with_point_masses(small_scene, small_plate, rows):
    """Independent check: eigenvalues of the full FE model K, M + W^T m W (not the modal basis)."""
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, [rigid_map(0.75)], F)
    eq = harmonic.equivalent_modes(modes, phi_p, sol, [0])
    W = point_operator(plate, pts.x.values, pts.y.values).w
    M = plate.fe.M + W.T @ sp.diags(pts.particle_mass_kg.values) @ W
    lam = spla.eigsh(plate.fe.K, k=1, M=M, sigma=-1.0, which="LM")[0]
    f_fe = np.sqrt(lam[0]) / (2 * np.pi)
    assert float(eq.frequency[0]) == pytest.approx(f_fe, rel=0.01)  # modal truncation at 2x the band
    assert float(eq.frequency[0]) < modes.frequency.values[0]
    assert float(eq.damping_ratio[0]) < modes.damping_ratio.values[0]  # same damping force, more mass


def test_solution_is_a_fixed_point_of_the_describing_function(small_scene, small_plate, synthetic_map, rows):
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    ds = synthetic_map()
    sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, [ds], F)
    assert sol.converged.all()
    u = sol.cell_accel.values
    assert u.max() > 1.5  # the bed flies near resonance: the test is nonlinear
    ratio, _ = DescribingFunction(ds).dynamic_mass_ratio(u, F[:, None])
    D = ratio * pts.particle_mass_kg.values
    a_p, a_s = _direct(modes, phi_p, phi_s, D, F)
    np.testing.assert_allclose(np.abs(a_p) / G, u, rtol=1e-5)
    np.testing.assert_allclose(sol.frf.values[:, :, 0], a_s / (0.5 * G), rtol=1e-5)


def test_particles_add_damping_and_bare_plate_is_exact(small_scene_factory, small_plate, synthetic_map):
    _, modes = small_plate
    bare = small_scene_factory(fill=0.0)
    with pytest.warns(RuntimeWarning, match="did not settle inside the solved band"):  # 3 modes above 300 Hz
        sol, eq = harmonic.solve_scene(bare, plate_and_modes=small_plate)
    k = harmonic.target_modes(modes, list(bare.excited_damping))
    np.testing.assert_allclose(eq.damping_ratio.values, modes.damping_ratio.values[k], rtol=1e-9)
    np.testing.assert_allclose(eq.frequency.values, modes.frequency.values[k], rtol=1e-9)
    treated = small_scene_factory(fill=0.75)
    with pytest.warns(RuntimeWarning, match="did not settle"):
        sol, eq_t = harmonic.solve_scene(treated, maps=[synthetic_map()], plate_and_modes=small_plate)
    assert float(eq_t.damping_ratio[0]) > 1.5 * float(eq.damping_ratio[0])
    assert sol.attrs["particle_mass_kg"] == pytest.approx(2400 * 27 * 1180 * 4 / 3 * np.pi * 1e-9, rel=1e-9)


def test_more_points_per_patch_change_little(small_scene, small_plate, synthetic_map, rows):
    """The sampling assumption: 4 x 4 points vs 6 x 6 for the 250 mm patch (around mode 1)."""
    plate, modes = small_plate
    res = []
    band = np.arange(120.0, 200.0, 0.5)
    for n in (4, 6):
        pts, phi_p, phi_s = rows(plate, modes, small_scene, n)
        sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, [synthetic_map()], band)
        res.append(harmonic.equivalent_modes(modes, phi_p, sol, [0]))
    assert float(res[0].frequency[0]) == pytest.approx(float(res[1].frequency[0]), rel=0.005)
    assert float(res[0].damping_ratio[0]) == pytest.approx(float(res[1].damping_ratio[0]), rel=0.05)


def test_non_convergence_is_loud(small_scene, small_plate, synthetic_map, rows):
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    with pytest.warns(RuntimeWarning, match="did not converge"):
        sol = harmonic.harmonic_balance(modes, phi_p, phi_s, pts, [synthetic_map()], F, max_iter=0)
    assert not sol.converged.all()
    assert sol.attrs["converged_all"] == 0


def test_leaving_the_map_is_loud(small_scene, small_plate, synthetic_map, rows):
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    with pytest.warns(RuntimeWarning, match="beyond the map's largest"):
        harmonic.harmonic_balance(modes, phi_p, phi_s, pts, [synthetic_map(accel_max=1.2)], F)


def test_bad_input(small_scene, small_plate, rows):
    plate, modes = small_plate
    pts, phi_p, phi_s = rows(plate, modes, small_scene)
    rm = [rigid_map(0.75)]
    with pytest.raises(InputError):
        harmonic.harmonic_balance(modes, phi_p, phi_s, pts, rm, F[::-1])
    with pytest.raises(InputError):
        harmonic.harmonic_balance(modes, phi_p, phi_s, pts, rm, F, base_accel_g=-1.0)
    with pytest.raises(InputError):
        harmonic.harmonic_balance(modes, phi_p[:3], phi_s, pts, rm, F)
    with pytest.raises(InputError):
        harmonic.harmonic_balance(modes, phi_p, phi_s, pts, [], F)
    with pytest.raises(InputError):
        harmonic.patch_points(small_scene.patches, 0)
    random = replace(small_scene, excitation=replace(small_scene.excitation, kind="random"))
    with pytest.raises(InputError, match="sweep or stepped-sine"):
        harmonic.solve_scene(random, plate_and_modes=small_plate)
