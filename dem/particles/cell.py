"""Geometry of a regular hexagonal honeycomb cell closed by the two face sheets.

Cell frame: origin at the cell centre (mid-height of the core), Z normal to the plate,
hexagon flats facing +/-Y (walls 1 and 2 of the paper at y = +/- sqrt(3)/2 R).
Defaults are the paper's CR 3/16 core: inscribed diameter 4.76 mm, height 25.4 mm.
"""

from dataclasses import dataclass
import math

from hcdamp.data.errors import InputError

__all__ = ["CellGeometry"]


@dataclass(frozen=True)
class CellGeometry:
    """A hexagonal prism cell.

    Parameters
    ----------
    inscribed_diameter_m : float
        Diameter of the hexagon's inscribed circle (m); circumradius R = d / sqrt(3).
    height_m : float
        Distance between the face sheets (core thickness t_c, m).
    """

    inscribed_diameter_m: float = 4.76e-3
    height_m: float = 25.4e-3

    def __post_init__(self):
        for name in ("inscribed_diameter_m", "height_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"cell {name} must be a positive number, got {value!r}")

    @property
    def inradius(self):
        """Distance from the axis to each hexagon wall (m)."""
        return self.inscribed_diameter_m / 2

    @property
    def circumradius(self):
        """The paper's R (m): centre to hexagon corner."""
        return self.inscribed_diameter_m / math.sqrt(3.0)

    @property
    def half_height(self):
        """Distance from the centre to each face sheet (m)."""
        return self.height_m / 2

    @property
    def volume(self):
        """Cell volume (m^3)."""
        return 2.0 * math.sqrt(3.0) * self.inradius**2 * self.height_m

    def check_fits(self, radius):
        """Raise :class:`InputError` unless a sphere of `radius` (m) fits in the cell."""
        if not radius < min(self.inradius, self.half_height):
            raise InputError(
                f"a sphere of radius {radius * 1e3:g} mm does not fit in a cell of inscribed diameter "
                f"{self.inscribed_diameter_m * 1e3:g} mm and height {self.height_m * 1e3:g} mm")
