"""Particle counts from fill fractions and initial packings by sequential deposition.

The paper's fill fraction F is nominal: 86400 particles in 2400 cells make a "100%"
cell hold 36 particles, so N = round(36 F) (docs/theory.md).  Packings are built by random
sequential deposition (each sphere dropped at the lowest of many random positions where
it rests on the floor or on spheres below), then settled dynamically by the engine.
"""

import math

import numpy as np

from hcdamp.data.errors import InputError

__all__ = ["particles_for_fill", "deposit", "FULL_CELL_PARTICLES"]

FULL_CELL_PARTICLES = 36


def particles_for_fill(fill):
    """Particles per cell N = round(36 F) for a fill fraction `fill` in (0, 1]."""
    if not (isinstance(fill, (int, float)) and math.isfinite(fill) and 0 < fill <= 1):
        raise InputError(f"fill fraction must be in (0, 1] (0.75, not 75), got {fill!r}")
    n = int(round(FULL_CELL_PARTICLES * fill))
    if n < 1:
        raise InputError(f"fill fraction {fill} gives no particle per cell (N = round(36 F) = 0)")
    return n


def deposit(n, geometry, radius, rng, candidates=64, gap=1e-3):
    """Random sequential deposition of `n` spheres in a cell (cell frame, m).

    Parameters
    ----------
    n : int
        Number of spheres.
    geometry : dem.particles.cell.CellGeometry
    radius : float
        Sphere radius (m).
    rng : numpy.random.Generator
    candidates : int
        Random horizontal positions tried per sphere; the lowest resting one wins.
    gap : float
        Clearance between spheres and to the walls, as a fraction of the radius.

    Returns
    -------
    numpy.ndarray
        (n, 3) centre positions, no overlaps.

    Raises
    ------
    InputError
        If the spheres cannot fit in the cell.
    """
    geometry.check_fits(radius)
    inner = geometry.inradius - radius * (1 + gap)
    floor = -geometry.half_height + radius * (1 + gap)
    ceiling = geometry.half_height - radius * (1 + gap)
    diam = 2 * radius * (1 + gap)
    pos = np.empty((n, 3))
    c30 = math.sqrt(3.0) / 2
    for k in range(n):
        xy = np.empty((0, 2))
        while len(xy) < candidates:  # uniform in the inner hexagon by rejection
            trial = rng.uniform(-inner / c30, inner / c30, size=(2 * candidates, 2))
            x, y = trial[:, 0], trial[:, 1]
            ok = (np.abs(y) <= inner) & (np.abs(c30 * x + 0.5 * y) <= inner) & (np.abs(c30 * x - 0.5 * y) <= inner)
            xy = np.concatenate([xy, trial[ok]])
        xy = xy[:candidates]
        z = np.full(candidates, floor)
        if k:
            d2 = ((xy[:, None, :] - pos[None, :k, :2]) ** 2).sum(-1)
            under = d2 < diam**2
            rest = pos[None, :k, 2] + np.sqrt(np.where(under, diam**2 - d2, 0.0))
            z = np.maximum(z, np.where(under, rest, -np.inf).max(axis=1))
        best = int(np.argmin(z))
        if z[best] > ceiling:
            raise InputError(
                f"{n} spheres of radius {radius * 1e3:g} mm do not fit in the cell "
                f"(only {k} could be placed)")
        pos[k, :2] = xy[best]
        pos[k, 2] = z[best]
    return pos
