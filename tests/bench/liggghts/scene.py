"""Write the LIGGGHTS files of the one-cell reference scene (and arrays of such cells).

The scene is the paper's honeycomb cell as the project models it (docs/theory.md, "Particles in
cells"): a closed regular hexagonal prism, inscribed-circle diameter 4.76 mm, height 25.4 mm (the
core thickness), holding 36 acrylic spheres of radius 1 mm and density 1180 kg/m^3.  An array of
``n`` cells places ``n`` such prisms side by side on a square grid of pitch 7 mm; the prisms share no
wall, so the cells are independent samples of the same bed, vibrated together.

Two files are written for a scene called ``NAME``:

``NAME.stl``
    ASCII STL of every prism: each side wall as two triangles and each end cap as a fan of six
    triangles around its centre.  The bottom of every cell is at z = 0.
``NAME.data``
    A LIGGGHTS ``atom_style granular`` data file (``id type diameter density x y z``), particle type 1,
    wall type 2 in ``vib.in``.  Spheres start in layers of three on a circle of radius 1.2 mm about
    the cell axis, one layer every 1.65 mm, each layer turned by 60 degrees against the one below
    (and every cell's pattern turned by a further 0.37 rad, so the cells of an array do not start
    identically); gravity settles them before the vibration starts.

Standard library only, so it runs with any Python 3 beside a LIGGGHTS installation::

    python3 tests/bench/liggghts/scene.py cell1 OUT_DIR        # one cell
    python3 tests/bench/liggghts/scene.py cells32 OUT_DIR      # 32 cells
"""

import math
import sys
from pathlib import Path

INSCRIBED_DIAMETER_M = 4.76e-3
CIRCUMRADIUS_M = INSCRIBED_DIAMETER_M / math.sqrt(3.0)
HEIGHT_M = 25.4e-3
PARTICLE_RADIUS_M = 1.0e-3
PARTICLE_DENSITY = 1180.0  # kg/m^3, acrylic
PARTICLES_PER_CELL = 36
PITCH_M = 7.0e-3  # centre spacing of the cells of an array (no shared walls)
LAYER_RADIUS_M = 1.2e-3
LAYER_SPACING_M = 1.65e-3
FLOOR_GAP_M = 0.05e-3  # first layer starts this far above the floor
MARGIN_M = 4.0e-3  # simulation box beyond the outermost walls, in x and y


def hexagon(cx, cy, z):
    """The six corners of the cell's cross-section at height `z`, counter-clockwise."""
    return [(cx + CIRCUMRADIUS_M * math.cos(k * math.pi / 3), cy + CIRCUMRADIUS_M * math.sin(k * math.pi / 3), z)
            for k in range(6)]


def prism_triangles(cx, cy):
    """Triangles of one closed prism centred on (`cx`, `cy`): side walls, then floor and lid fans."""
    low, high = hexagon(cx, cy, 0.0), hexagon(cx, cy, HEIGHT_M)
    triangles = []
    for k in range(6):
        k1 = (k + 1) % 6
        triangles += [(low[k], low[k1], high[k1]), (low[k], high[k1], high[k])]
    floor, lid = (cx, cy, 0.0), (cx, cy, HEIGHT_M)
    for k in range(6):
        k1 = (k + 1) % 6
        triangles += [(floor, low[k1], low[k]), (lid, high[k], high[k1])]
    return triangles


def unit_normal(a, b, c):
    """Unit normal of triangle (a, b, c) by the right-hand rule (zero vector if degenerate)."""
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    size = math.sqrt(sum(x * x for x in n))
    return tuple(x / size for x in n) if size else (0.0, 0.0, 0.0)


def sphere_centres(cx, cy, turn):
    """Initial centres of the cell's 36 spheres: layers of three, each layer turned by 60 degrees."""
    centres = []
    layer = 0
    while len(centres) < PARTICLES_PER_CELL:
        z = PARTICLE_RADIUS_M + FLOOR_GAP_M + layer * LAYER_SPACING_M
        for k in range(min(3, PARTICLES_PER_CELL - len(centres))):
            angle = 0.1 + turn + (math.pi / 3) * (layer % 2) + (2 * math.pi / 3) * k
            centres.append((cx + LAYER_RADIUS_M * math.cos(angle), cy + LAYER_RADIUS_M * math.sin(angle), z))
        layer += 1
    return centres


def cell_centres(cells):
    """(x, y) of each cell of an array of `cells` on a near-square grid of pitch ``PITCH_M``."""
    columns = math.ceil(math.sqrt(cells))
    return [((i % columns) * PITCH_M, (i // columns) * PITCH_M) for i in range(cells)], columns


def write_scene(cells, name, folder="."):
    """Write ``NAME.stl`` and ``NAME.data`` of an array of `cells` closed cells into `folder`.

    Returns the paths written (STL, data).
    """
    folder = Path(folder)
    centres, columns = cell_centres(cells)
    rows = math.ceil(cells / columns)
    triangles, spheres = [], []
    for i, (cx, cy) in enumerate(centres):
        triangles += prism_triangles(cx, cy)
        spheres += sphere_centres(cx, cy, turn=0.37 * i)
    stl = folder / f"{name}.stl"
    with open(stl, "w") as f:
        f.write(f"solid {name}\n")
        for tri in triangles:
            f.write(" facet normal {:g} {:g} {:g}\n  outer loop\n".format(*unit_normal(*tri)))
            for vertex in tri:
                f.write("   vertex {:.9e} {:.9e} {:.9e}\n".format(*vertex))
            f.write("  endloop\n endfacet\n")
        f.write(f"endsolid {name}\n")
    lo = (-MARGIN_M, -MARGIN_M, -1e-3)
    hi = ((columns - 1) * PITCH_M + MARGIN_M, (rows - 1) * PITCH_M + MARGIN_M, HEIGHT_M + 1e-3)
    data = folder / f"{name}.data"
    with open(data, "w") as f:
        f.write(f"hcdamp reference cell scene {name}: id type diameter density x y z\n\n")
        f.write(f"{len(spheres)} atoms\n2 atom types\n\n")
        for axis, a, b in zip("xyz", lo, hi):
            f.write(f"{a:.9e} {b:.9e} {axis}lo {axis}hi\n")
        f.write("\nAtoms\n\n")
        for i, (x, y, z) in enumerate(spheres, start=1):
            f.write(f"{i} 1 {2 * PARTICLE_RADIUS_M:.6e} {PARTICLE_DENSITY:.6e} {x:.9e} {y:.9e} {z:.9e}\n")
    return stl, data


def cells_in(name):
    """Number of cells of a scene name: ``cell1`` -> 1, ``cells32`` -> 32."""
    digits = name.lstrip("cels")
    if not name.startswith("cell") or not digits.isdigit() or int(digits) < 1:
        raise ValueError(f"scene name {name!r}: expected cell1 or cells<N>")
    return int(digits)


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__.split("\n\n")[-1])
    scene = sys.argv[1]
    out = Path(sys.argv[2]) if len(sys.argv) == 3 else Path(".")
    out.mkdir(parents=True, exist_ok=True)
    for path in write_scene(cells_in(scene), scene, out):
        print(path)
