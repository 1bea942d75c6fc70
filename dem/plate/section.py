"""Sandwich section of the honeycomb plate: bending, transverse shear and inertia per area.

The symmetric laminate (two face sheets on a honeycomb core) is reduced to one
Mindlin-Reissner plate (docs/theory.md, "The plate"):

* the face sheets carry bending, ``D = E_f t_f d^2 / (2 (1 - nu^2))`` with
  ``d = t_c + t_f`` the distance between face mid-planes (the core's in-plane
  moduli, 1e4 Pa in Table 1, are negligible);
* the core carries transverse shear, ``S_x = G_xz d^2 / t_c`` (X along the length L)
  and ``S_y = G_yz d^2 / t_c``, with shear factor 1 (no 5/6 on top);
* mass per area and rotary inertia per area are those of faces plus core.
"""

from dataclasses import dataclass

import numpy as np

from hcdamp.data import PlateProperties, load_plate
from hcdamp.data.errors import InputError


@dataclass(frozen=True)
class Section:
    """Stiffness and inertia of the sandwich per unit plate area.

    Attributes
    ----------
    bending_stiffness : float
        ``D``, N m (isotropic bending of the face-sheet pair).
    poisson : float
        Poisson ratio of the bending constitutive matrix.
    shear_stiffness_x, shear_stiffness_y : float
        ``S_x`` (X-Z plane), ``S_y`` (Y-Z plane), N/m.
    mass_per_area : float
        kg/m^2.
    rotary_inertia : float
        Rotary inertia per area, kg (kg m^2 per m^2), about the mid-plane.
    """

    bending_stiffness: float
    poisson: float
    shear_stiffness_x: float
    shear_stiffness_y: float
    mass_per_area: float
    rotary_inertia: float

    def __post_init__(self):
        for name in ("bending_stiffness", "shear_stiffness_x", "shear_stiffness_y", "mass_per_area"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"section {name} must be a positive finite number, got {value!r}")
        if not (np.isfinite(self.rotary_inertia) and self.rotary_inertia >= 0):
            raise InputError(f"section rotary_inertia must be >= 0, got {self.rotary_inertia!r}")
        if not -1 < self.poisson < 0.5:
            raise InputError(f"section Poisson ratio must be in (-1, 0.5), got {self.poisson!r}")

    def bending_matrix(self):
        """Return the 3x3 bending constitutive matrix, N m, acting on (k_xx, k_yy, 2 k_xy)."""
        nu = self.poisson
        return self.bending_stiffness * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1.0 - nu) / 2.0]])

    def shear_matrix(self):
        """Return the 2x2 transverse shear matrix, N/m, acting on (gamma_xz, gamma_yz)."""
        return np.diag([self.shear_stiffness_x, self.shear_stiffness_y])


def sandwich_section(props=None):
    """Return the :class:`Section` of a sandwich plate.

    Parameters
    ----------
    props : data.PlateProperties, optional
        Geometry and materials (SI units); Table 1 (:func:`hcdamp.data.load_plate`) by default.

    Returns
    -------
    Section
        For Table 1: D = 6645 N m, S_x = 4.79e6 N/m, S_y = 2.31e6 N/m,
        2.2153 kg/m^2.
    """
    p = load_plate() if props is None else props
    if not isinstance(p, PlateProperties):
        raise InputError(f"plate properties must be a data.PlateProperties, got {type(p).__name__}")
    tf, tc = p.face_thickness_m, p.core_thickness_m
    d = tc + tf
    nu = p.face_poisson
    faces_inertia = 2.0 * p.face_density_kg_m3 * (tf**3 / 12.0 + tf * (d / 2.0) ** 2)
    return Section(
        bending_stiffness=p.face_youngs_modulus_pa * tf * d**2 / (2.0 * (1.0 - nu**2)),
        poisson=nu,
        shear_stiffness_x=p.gxz_pa * d**2 / tc,
        shear_stiffness_y=p.gyz_pa * d**2 / tc,
        mass_per_area=2.0 * p.face_density_kg_m3 * tf + p.core_density_kg_m3 * tc,
        rotary_inertia=faces_inertia + p.core_density_kg_m3 * tc**3 / 12.0,
    )
