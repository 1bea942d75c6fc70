"""Hand-written Universal File blocks (formats of the I-DEAS/UFF dataset descriptions).

Small, format-conformant text written for the tests: 164 unit systems, 18 coordinate
systems, 2411 nodes and 55 modes with six components.
"""

import numpy as np


def ascii58(ordinate_label, ordinate_spec=1, denom_label="NONE", denom_spec=0, values=None):
    """A hand-written ASCII 58 FRF block (format of the UFF 58 specification)."""
    values = (1.0 + 0.1j) * np.arange(1, 9) if values is None else values
    lines = ["    -1", "    58", "Test FRF", "NONE", "01-Jan-25 00:00:00", "NONE", "NONE",
             "    4         0    0         0 NONE               5   3 NONE               1   3",
             f"{6:10d}{values.size:10d}{1:10d}{0.0:13.5e}{0.5:13.5e}{0.0:13.5e}",
             f"{18:10d}{0:5d}{0:5d}{0:5d} {'Frequency':<20} {'Hz':<20}",
             f"{ordinate_spec:10d}{0:5d}{0:5d}{0:5d} {'Frequency Function':<20} {ordinate_label:<20}",
             f"{denom_spec:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20} {denom_label:<20}",
             f"{0:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20} {'NONE':<20}"]
    flat = np.empty(2 * values.size)
    flat[0::2], flat[1::2] = values.real, values.imag
    for i in range(0, flat.size, 4):
        lines.append("".join(f"{v:20.11e}" for v in flat[i:i + 4]))
    lines.append("    -1")
    return "\n".join(lines) + "\n"


def uff164(length, force, name="USER_DEFINED", code=9):
    """Dataset 164: factors that divide file units into SI (length 1000 = millimetres)."""
    return ("    -1\n   164\n"
            f"{code:10d} {name:<20}{2:10d}\n"
            f"{length:25.16E}{force:25.16E}{1.0:25.16E}\n{273.15:25.16E}\n    -1\n")


def uff18(systems):
    """Dataset 18, Cartesian systems: [(number, origin, point on +x, point in the xz plane)]."""
    lines = ["    -1", "    18"]
    for num, o, x, xz in systems:
        lines.append(f"{num:10d}{0:10d}{0:10d}{8:10d}{1:10d}")
        lines.append(f"CS{num}")
        lines.append("".join(f"{v:13.5E}" for v in list(o) + list(x)))
        lines.append("".join(f"{v:13.5E}" for v in xz))
    return "\n".join(lines + ["    -1"]) + "\n"


def uff2411(nodes):
    """Dataset 2411: [(node, definition cs, displacement cs, (x, y, z))], double precision."""
    lines = ["    -1", "  2411"]
    for n, dcs, pcs, xyz in nodes:
        lines.append(f"{n:10d}{dcs:10d}{pcs:10d}{11:10d}")
        lines.append("".join(f"{v:25.16E}" for v in xyz))
    return "\n".join(lines + ["    -1"]) + "\n"


def uff55(nodes, shapes, freq, per_node=6):
    """Dataset 55, real normal mode (analysis type 2, real data): shapes (n_nodes, per_node)."""
    lines = ["    -1", "    55", "six-component mode", "NONE", "NONE", "NONE", "NONE",
             f"{1:10d}{2:10d}{3 if per_node == 6 else 2:10d}{8:10d}{2:10d}{per_node:10d}",
             f"{2:10d}{4:10d}{1:10d}{1:10d}",
             "".join(f"{v:13.5E}" for v in (freq, 1.0, 0.0, 0.0))]
    for n, row in zip(nodes, shapes):
        lines.append(f"{n:10d}")
        lines.append("".join(f"{v:13.5E}" for v in row))
    return "\n".join(lines + ["    -1"]) + "\n"


def rotated_about_x(num):
    """A system turned 180° about global X: local z = -Z, local y = -Y."""
    return num, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 0.0, -1.0)


def shape_rows(n_nodes, seed=2):
    """Distinct six-component values per node (none zero)."""
    rng = np.random.default_rng(seed)
    return np.round(rng.uniform(0.1, 1.0, (n_nodes, 6)) * rng.choice([-1, 1], (n_nodes, 6)), 4)
