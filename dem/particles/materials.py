"""Effective elastic constants of a contact between two elastic bodies.

Hertz and Mindlin theory reduce a contact of two bodies to effective constants:

* contact modulus  1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2,
* shear modulus    1/G* = 2 (2 - nu1)(1 + nu1)/E1 + 2 (2 - nu2)(1 + nu2)/E2,
* radius           R* = r/2 (two equal spheres), R* = r (sphere on a plane),
* mass             m* = m/2 (two equal spheres), m* = m (sphere on a rigid wall).

For acrylic on acrylic (Table 2) G* = 0.317 GPa, acrylic on aluminium 0.609 GPa.
"""

import math

from hcdamp.data.errors import InputError

__all__ = ["contact_modulus", "contact_shear_modulus", "rayleigh_time", "check_material"]


def check_material(material):
    """Raise :class:`InputError` unless `material` has positive, finite moduli and density.

    Parameters
    ----------
    material : data.ParticleMaterial
        Density (kg/m^3), Young's modulus (Pa), Poisson ratio.
    """
    for name in ("density_kg_m3", "youngs_modulus_pa"):
        value = getattr(material, name)
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"material {material.name}: {name} must be positive and finite, got {value}")
    if not -1 < material.poisson < 0.5:
        raise InputError(f"material {material.name}: Poisson ratio must be in (-1, 0.5), got {material.poisson}")


def contact_modulus(a, b):
    """Hertz contact modulus E* (Pa) of materials `a` and `b` (``data.ParticleMaterial``)."""
    return 1.0 / ((1 - a.poisson**2) / a.youngs_modulus_pa + (1 - b.poisson**2) / b.youngs_modulus_pa)


def contact_shear_modulus(a, b):
    """Mindlin contact shear modulus G* (Pa) of materials `a` and `b`."""
    return 1.0 / (
        2 * (2 - a.poisson) * (1 + a.poisson) / a.youngs_modulus_pa
        + 2 * (2 - b.poisson) * (1 + b.poisson) / b.youngs_modulus_pa
    )


def rayleigh_time(material, radius_m):
    """Rayleigh-wave time (s) of a sphere: pi r sqrt(rho/G) / (0.1631 nu + 0.8766).

    3.6 us for the 1 mm acrylic spheres of Table 2.
    """
    shear = material.youngs_modulus_pa / (2 * (1 + material.poisson))
    return math.pi * radius_m * math.sqrt(material.density_kg_m3 / shear) / (0.1631 * material.poisson + 0.8766)
