"""Reference data of hcdamp (the paper's tables, the default sensor layout) and small loaders.

The paper's tables live in ``data/paper/*.toml`` (data, not code); the default sensor
layout in ``data/sensors.csv`` (an explicit assumption: the paper's Figure 6 is not
available).  Loaders return frozen dataclasses for parameter sets and xarray objects
for tables.  All values in SI units unless a name says otherwise.
"""

from dataclasses import dataclass
from importlib import resources
import csv
import io
import math
import tomllib

from hcdamp.data.errors import InputError


def _toml(name):
    return tomllib.loads(resources.files("hcdamp.data").joinpath("paper", name).read_text())


@dataclass(frozen=True)
class PlateProperties:
    """Sandwich plate of Table 1: geometry (m), face sheets and orthotropic core (Pa, kg/m^3).

    ``gxz_pa`` is the core's transverse shear modulus in the X-Z plane (X along the
    length L), ``gyz_pa`` in the Y-Z plane.
    """

    length_m: float
    width_m: float
    face_thickness_m: float
    core_thickness_m: float
    face_density_kg_m3: float
    face_youngs_modulus_pa: float
    face_poisson: float
    core_density_kg_m3: float
    gxz_pa: float
    gyz_pa: float
    cell_inscribed_diameter_m: float
    cell_foil_thickness_m: float

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise InputError(f"plate property {name} must be a finite number, got {value!r}")
            if name != "face_poisson" and value <= 0:
                raise InputError(f"plate property {name} must be positive, got {value!r}")
        if not 0 <= self.face_poisson < 0.5:
            raise InputError(f"face Poisson ratio must be in [0, 0.5), got {self.face_poisson}")


def load_plate(**overrides):
    """Return Table 1's plate, with optional field overrides (e.g. ``gxz_pa=1.7e8``).

    Returns
    -------
    PlateProperties
    """
    t = _toml("table1_plate.toml")
    g, f, c = t["geometry"], t["face"], t["core"]
    values = dict(
        length_m=g["length_m"],
        width_m=g["width_m"],
        face_thickness_m=g["face_thickness_m"],
        core_thickness_m=g["core_thickness_m"],
        face_density_kg_m3=f["density_kg_m3"],
        face_youngs_modulus_pa=f["youngs_modulus_pa"],
        face_poisson=f["poisson"],
        core_density_kg_m3=c["density_kg_m3"],
        gxz_pa=c["gxz_pa"],
        gyz_pa=c["gyz_pa"],
        cell_inscribed_diameter_m=g["cell_inscribed_diameter_m"],
        cell_foil_thickness_m=g["cell_foil_thickness_m"],
    )
    unknown = set(overrides) - set(values)
    if unknown:
        raise InputError(f"unknown plate properties: {', '.join(sorted(unknown))}")
    values.update(overrides)
    return PlateProperties(**values)


@dataclass(frozen=True)
class ParticleMaterial:
    """An elastic material of Table 2(a): density (kg/m^3), Young's modulus (Pa), Poisson."""

    name: str
    density_kg_m3: float
    youngs_modulus_pa: float
    poisson: float
    radius_m: float | None = None

    def __post_init__(self):
        if not (self.density_kg_m3 > 0 and self.youngs_modulus_pa > 0):
            raise InputError(f"material {self.name}: density and Young's modulus must be positive")
        if not -1 < self.poisson < 0.5:
            raise InputError(f"material {self.name}: Poisson ratio must be in (-1, 0.5)")
        if self.radius_m is not None and not self.radius_m > 0:
            raise InputError(f"material {self.name}: radius must be positive, got {self.radius_m}")

    @property
    def sphere_mass_kg(self):
        """Mass of one sphere of this material and radius, kg (None without a radius)."""
        return None if self.radius_m is None else self.density_kg_m3 * 4.0 / 3.0 * math.pi * self.radius_m**3


@dataclass(frozen=True)
class ContactPair:
    """A contact pair of Table 2(b): Coulomb friction coefficient and normal restitution."""

    friction: float
    restitution: float

    def __post_init__(self):
        if not self.friction >= 0:
            raise InputError(f"friction coefficient must be >= 0, got {self.friction}")
        if not 0 < self.restitution <= 1:
            raise InputError(f"restitution must be in (0, 1], got {self.restitution}")


def load_materials():
    """Return Table 2(a) as ``{name: ParticleMaterial}`` ("acrylic", "aluminium")."""
    t = _toml("table2_particles.toml")["materials"]
    return {name: ParticleMaterial(name=name, **v) for name, v in t.items()}


def load_contact_pair(a, b):
    """Return Table 2(b)'s :class:`ContactPair` for materials `a` and `b` (order free)."""
    pairs = _toml("table2_particles.toml")["pairs"]
    for key in (f"{a}-{b}", f"{b}-{a}"):
        if key in pairs:
            return ContactPair(**pairs[key])
    raise InputError(f"no contact data for the pair {a}-{b}; known: {', '.join(pairs)}")


def load_bare_modes():
    """Return Table 3 as a Dataset over ``mode`` (1..4): frequency (Hz), damping ratio, label.

    attrs ``other_modes_damping_ratio`` is the paper's 0.015 for every other mode.
    """
    import xarray as xr  # here, not at import: ``import data.errors`` stays light (CLI start)

    t = _toml("table3_bare_modes.toml")
    rows = t["mode"]
    return xr.Dataset(
        {
            "frequency": ("mode", [r["frequency_hz"] for r in rows], {"units": "Hz"}),
            "damping_ratio": ("mode", [r["damping_ratio"] for r in rows], {"units": "1"}),
        },
        coords={"mode": [r["index"] for r in rows], "label": ("mode", [r["label"] for r in rows])},
        attrs={"source": "paper Table 3", "other_modes_damping_ratio": t["other_modes_damping_ratio"]},
    )


def load_ansys_modes():
    """Return Table 4 (ANSYS frequencies, Hz) over ``mode`` 1..10 with shape labels.

    ``test_frequency`` is NaN for FE modes the test did not excite.
    """
    import numpy as np
    import xarray as xr

    rows = _toml("table4_ansys_modes.toml")["mode"]
    return xr.Dataset(
        {
            "frequency": ("mode", [r["frequency_hz"] for r in rows], {"units": "Hz"}),
            "test_frequency": ("mode", [r.get("test_frequency_hz", np.nan) for r in rows], {"units": "Hz"}),
        },
        coords={"mode": np.arange(1, len(rows) + 1), "label": ("mode", [r["label"] for r in rows])},
        attrs={"source": "paper Table 4 (ANSYS SHELL181, edges fixed)"},
    )


def load_damping_table():
    """Return Table 5: ``exp`` and ``comp`` damping ratios over (fill_fraction, mode); NaN = absent."""
    import numpy as np
    import xarray as xr

    t = _toml("table5_damping.toml")
    modes = t["modes"]
    rows = t["row"]
    nan = [np.nan] * len(modes)
    return xr.Dataset(
        {
            "exp": (("fill_fraction", "mode"), [r.get("exp", nan) for r in rows], {"units": "1"}),
            "comp": (("fill_fraction", "mode"), [r.get("comp", nan) for r in rows], {"units": "1"}),
        },
        coords={
            "fill_fraction": [r["fill_fraction"] for r in rows],
            "mode": np.arange(1, len(modes) + 1),
            "label": ("mode", modes),
        },
        attrs={"source": "paper Table 5 (centre patch 250 x 250 mm, 0.5 g sine sweep)"},
    )


def read_sensors_csv(text, source="sensors"):
    """Parse a sensor table ``name,x,y[,direction]`` (m, plate frame); ``#`` lines are comments.

    Parameters
    ----------
    text : str
        CSV text.
    source : str
        Name used in error messages.

    Returns
    -------
    xarray.Dataset
        Over ``channel``: coords ``x``, ``y`` (m) and ``direction``.
    """
    import xarray as xr  # here, not at import: ``import data.errors`` stays light (CLI start)

    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    reader = csv.DictReader(io.StringIO("\n".join(lines)))
    if reader.fieldnames is None or not {"name", "x", "y"} <= set(reader.fieldnames):
        raise InputError(f"{source}: expected a CSV header with name,x,y[,direction]")
    names, xs, ys, dirs = [], [], [], []
    for i, row in enumerate(reader, start=2):
        try:
            x, y = float(row["x"]), float(row["y"])
        except (TypeError, ValueError):
            raise InputError(f"{source}: line {i}: x and y must be numbers (metres)") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError(f"{source}: line {i}: x and y must be finite")
        names.append(row["name"].strip())
        xs.append(x)
        ys.append(y)
        dirs.append((row.get("direction") or "+Z").strip())
    if not names:
        raise InputError(f"{source}: no sensors")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"{source}: duplicate sensor names: {', '.join(dup)}")
    return xr.Dataset(
        coords={
            "channel": names,
            "x": ("channel", xs, {"units": "m"}),
            "y": ("channel", ys, {"units": "m"}),
            "direction": ("channel", dirs),
        },
        attrs={"source": source},
    )


def to_sensors_csv(sensors):
    """The text of a sensor table ``name,x,y,direction`` that :func:`read_sensors_csv` reads back exactly.

    Parameters
    ----------
    sensors : xarray.Dataset
        Over ``channel`` with coords ``x``, ``y`` (m) and optionally ``direction``.

    Returns
    -------
    str
        CSV text; coordinates as Python floats' shortest round-trip repr (never
        numpy's ``np.float64(...)``).
    """
    dirs = sensors["direction"].values if "direction" in sensors.coords else ["+Z"] * sensors.sizes["channel"]
    rows = [f"{c},{float(x)!r},{float(y)!r},{d}\n"
            for c, x, y, d in zip(sensors["channel"].values, sensors["x"].values, sensors["y"].values, dirs)]
    return "name,x,y,direction\n" + "".join(rows)


def load_sensors():
    """Return the default 13-sensor layout (an assumption, see ``data/sensors.csv``)."""
    text = resources.files("hcdamp.data").joinpath("sensors.csv").read_text()
    ds = read_sensors_csv(text, source="default layout (data/sensors.csv)")
    ds.attrs["assumption"] = "paper Figure 6 not available; layout of docs/theory.md"
    return ds
