"""Contact law of the cell DEM: Hertz-Tsuji normal force, Coulomb or Mindlin tangential.

Normal (paper eq 13 with its misprint corrected, docs/theory.md):
F_n = k_n d^(3/2) + alpha sqrt(m* k_n) d^(1/4) dd/dt,  k_n = (4/3) E* sqrt(R*),
alpha = -ln e sqrt(5 / (ln^2 e + pi^2)) (eq 15).  The law is self-similar, so the
restitution is the same at every impact speed, and eq 15 gives exactly e as long as
the force is not clamped at zero at the end of contact (it is not, here).

Tangential: ``"coulomb"`` is the paper's eq 16 regularised below ``v_reg`` and capped
so that the slip cannot reverse in a step; ``"mindlin"`` is a Cundall-Strack spring
k_t = 8 G* sqrt(R* d) whose force is capped at mu |F_n|,
plus, while the contact sticks, the LIGGGHTS tangential damping
2 sqrt(5/6) |beta| sqrt(k_t m*), beta = ln e / sqrt(ln^2 e + pi^2) (LIGGGHTS 3.8
``hertz tangential history``, whose normal law equals eq 13/15 exactly).
"""

from dataclasses import dataclass
import math

from hcdamp.data import ContactPair, ParticleMaterial
from hcdamp.data.errors import InputError
from hcdamp.dem.particles.materials import check_material, contact_modulus, contact_shear_modulus

__all__ = ["ContactModel", "damping_alpha", "contact_time", "CONTACT_MODELS"]

CONTACT_MODELS = ("coulomb", "mindlin")


def damping_alpha(restitution):
    """Tsuji damping constant alpha of eq 15 for normal restitution `restitution` in (0, 1]."""
    if not 0 < restitution <= 1:
        raise InputError(f"restitution must be in (0, 1], got {restitution}")
    ln = math.log(restitution)
    return -ln * math.sqrt(5.0 / (ln * ln + math.pi**2))


# elastic Hertz contact duration t_c = 2 (d_max / v) int_0^1 (1 - u^(5/2))^(-1/2) du,
# d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5): t_c = TC_CONST (m*^2 / (R* E*^2 v))^(1/5)
TC_CONST = 0.8 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9) * (15 / 16) ** 0.4  # 2.86827


def contact_time(mass_eff, radius_eff, modulus_eff, speed):
    """Elastic Hertz contact duration (s): 2.86827 (m*^2 / (R* E*^2 v))^(1/5), exact.

    Parameters
    ----------
    mass_eff, radius_eff, modulus_eff : float
        m* (kg), R* (m), E* (Pa).
    speed : float
        Normal impact speed (m/s).
    """
    return TC_CONST * (mass_eff**2 / (radius_eff * modulus_eff**2 * speed)) ** 0.2


@dataclass(frozen=True)
class ContactModel:
    """Everything the kernels need to know about the contacts of one kind of cell.

    Parameters
    ----------
    particle, wall : data.ParticleMaterial
        Sphere material (with ``radius_m``) and wall material (rigid plane).
    pp, pw : data.ContactPair
        Friction and restitution particle-particle and particle-wall.
    tangential : {"mindlin", "coulomb"}
    v_reg : float
        Coulomb regularisation speed (m/s): below it friction is a dashpot.
    """

    particle: ParticleMaterial
    wall: ParticleMaterial
    pp: ContactPair
    pw: ContactPair
    tangential: str = "mindlin"
    v_reg: float = 1e-4

    def __post_init__(self):
        check_material(self.particle)
        check_material(self.wall)
        if self.particle.radius_m is None or not self.particle.radius_m > 0:
            raise InputError(f"particle radius must be positive, got {self.particle.radius_m}")
        if self.tangential not in CONTACT_MODELS:
            raise InputError(f"contact model must be one of {', '.join(CONTACT_MODELS)}, got {self.tangential!r}")
        for pair in (self.pp, self.pw):
            damping_alpha(pair.restitution)
            if not (math.isfinite(pair.friction) and pair.friction >= 0):
                raise InputError(f"friction coefficient must be >= 0, got {pair.friction}")
        if not (math.isfinite(self.v_reg) and self.v_reg > 0):
            raise InputError(f"Coulomb regularisation speed must be positive, got {self.v_reg}")

    @property
    def radius(self):
        """Sphere radius r (m)."""
        return self.particle.radius_m

    @property
    def mass(self):
        """Sphere mass (kg)."""
        return self.particle.density_kg_m3 * 4.0 / 3.0 * math.pi * self.radius**3

    def effective(self, kind):
        """(m* kg, R* m, E* Pa, G* Pa) for `kind` "pp" (two spheres) or "pw" (sphere-wall)."""
        if kind == "pp":
            return (self.mass / 2, self.radius / 2, contact_modulus(self.particle, self.particle),
                    contact_shear_modulus(self.particle, self.particle))
        return (self.mass, self.radius, contact_modulus(self.particle, self.wall),
                contact_shear_modulus(self.particle, self.wall))

    def coefficients(self, kind):
        """Kernel coefficients of `kind` ("pp" or "pw").

        Returns
        -------
        dict
            ``kn`` (N/m^1.5), ``cn`` (damping c_n, N s/m^1.25), ``kt`` (N/m^1.5, k_t =
            kt sqrt(d)), ``ct`` (tangential damping / d^(1/4)), ``mu``, ``mt`` ((2/7) m*, kg).
        """
        m, r, e_star, g_star = self.effective(kind)
        pair = self.pp if kind == "pp" else self.pw
        kn = 4.0 / 3.0 * e_star * math.sqrt(r)
        kt = 8.0 * g_star * math.sqrt(r)
        ln = math.log(pair.restitution)
        beta = -ln / math.sqrt(ln * ln + math.pi**2)
        return dict(
            kn=kn,
            cn=damping_alpha(pair.restitution) * math.sqrt(m * kn),
            kt=kt,
            ct=2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(kt * m),
            mu=pair.friction,
            mt=2.0 / 7.0 * m,
        )

    def shortest_contact_time(self, speed):
        """Shortest elastic contact duration (s) over pair and wall contacts at `speed` (m/s)."""
        return min(contact_time(*self.effective(kind)[:3], speed) for kind in ("pp", "pw"))
