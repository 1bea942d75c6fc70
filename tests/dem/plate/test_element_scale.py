"""Element-wise section properties of build_plate (element_scale): uniform = global, local patch physics."""

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from hcdamp.data import load_plate
from hcdamp.data.errors import InputError
from hcdamp.dem.plate import build_plate, solve_eigen
from hcdamp.dem.plate.model import box_scale

MESH = "28x26"  # 50 mm elements: a 100 x 100 mm patch is 2 x 2 elements
PATCH = ((0.25, 0.35), (0.15, 0.25))  # m, off-centre (plate frame, origin at the centre)


def _rel(A, B):
    return sla.norm(A - B) / sla.norm(B)


def test_uniform_factors_equal_the_global_property_change():
    p0 = load_plate()
    scaled = build_plate(mesh="14x13", element_scale={"bending": 0.9, "shear_x": 0.85, "shear_y": 1.1, "mass": 1.05})
    props = load_plate(face_youngs_modulus_pa=0.9 * p0.face_youngs_modulus_pa, gxz_pa=0.85 * p0.gxz_pa,
                       gyz_pa=1.1 * p0.gyz_pa, face_density_kg_m3=1.05 * p0.face_density_kg_m3,
                       core_density_kg_m3=1.05 * p0.core_density_kg_m3)
    ref = build_plate(props=props, mesh="14x13")
    assert _rel(scaled.fe.K, ref.fe.K) < 1e-12 and _rel(scaled.fe.M, ref.fe.M) < 1e-12
    for name in ("bending", "shear_x", "shear_y"):
        assert _rel(scaled.stiffness_parts[name], ref.stiffness_parts[name]) < 1e-12
    # all factors 1 (array form) is the nominal plate exactly
    ones = build_plate(mesh="14x13", element_scale={"shear_x": np.ones(14 * 13)})
    assert _rel(ones.fe.K, build_plate(mesh="14x13").fe.K) == 0.0


@pytest.fixture(scope="module")
def nominal():
    plate = build_plate(mesh=MESH)
    return plate, solve_eigen(plate.fe.K, plate.fe.M, 8)


def _patched(factor):
    soft = box_scale(*PATCH, factor)
    return build_plate(mesh=MESH, element_scale={"shear_x": soft, "shear_y": soft})


def test_soft_patch_lowers_frequencies_by_the_shear_energy_it_holds(nominal):
    plate, (f0, phi) = nominal
    lam0 = (2 * np.pi * f0) ** 2  # mass-normalised phi: phi^T K phi = lambda
    # First-order perturbation: d lambda_k = phi_k^T dK phi_k (dK = the patch's share of the core
    # shear stiffness times the factor change); a 1% softening leaves an O(1%) second-order remainder.
    small = _patched(0.99)
    dK = small.fe.K - plate.fe.K
    predicted = np.sum(phi * (dK @ phi), axis=0)
    f1, _ = solve_eigen(small.fe.K, small.fe.M, 8)
    np.testing.assert_allclose((2 * np.pi * f1) ** 2 - lam0, predicted, rtol=0.02)
    assert np.all(predicted < 0)
    # The drop follows where the mode strains the core: the modes differ by more than 10x.
    assert np.abs(predicted).max() > 10 * np.abs(predicted).min()
    # -40% core shear over 100 x 100 mm: every frequency drops (Weyl: dK <= 0), the first no
    # further than its Rayleigh quotient with the nominal shape allows.
    soft = _patched(0.6)
    f2, _ = solve_eigen(soft.fe.K, soft.fe.M, 8)
    dK = soft.fe.K - plate.fe.K
    assert np.all(f2 < f0)
    assert (2 * np.pi * f2[0]) ** 2 <= lam0[0] + phi[:, 0] @ (dK @ phi[:, 0])
    assert "shear_x" in soft.meta["element_scale"]


def test_element_scale_bad_input():
    with pytest.raises(InputError, match="unknown parts"):
        build_plate(mesh="4x4", element_scale={"gxz": 0.5})
    with pytest.raises(InputError, match="finite and > 0"):
        build_plate(mesh="4x4", element_scale={"mass": -1.0})
    with pytest.raises(InputError, match="one per element"):
        build_plate(mesh="4x4", element_scale={"shear_x": np.ones(5)})
    with pytest.raises(InputError, match="must be a dict"):
        build_plate(mesh="4x4", element_scale=[0.5])
