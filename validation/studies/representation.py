"""Why L1 damps more than the paper's Table 5: variants of the L1 computation.

Every function here runs the L1 surrogate (:mod:`hcdamp.dem.coupling.harmonic` with the
describing-function maps of :mod:`hcdamp.dem.coupling.surrogate`) on the paper's centre-patch
scene and changes ONE thing, so that its effect on the four excited modes can be read
off beside Table 5.  No particle parameter is fitted: Table 2's values stay as given;
the only knobs are the ones the paper's method leaves open.

* :func:`acting_cells_sweep` - representation / scaling: how many of the patch's
  2400 cells act on the plate (the particle mass that loads it).  The paper applies
  "the sum of the damping forces arising from the neighbouring cells" of a
  representative node (the node's cell and the six around it: 7 cells) at that node;
  :func:`paper_literal_cells` counts what that gives for a mesh of the paper's kind.
* :func:`match_acting_cells` - where each mode's damping meets the paper's values
  (the test of the scaling hypothesis: one number should fit all modes and fills).
* :func:`paper_error` - relative error against Table 5 and its mean/max.
* :func:`amplitude_sweep` - the response-amplitude coupling (base level).
* :func:`contact_comparison` - maps of different contact models at one fill.
* :func:`frequency_independent_map` - the map without the bed's own contact dynamics
  (its lowest-frequency column everywhere), to test where the mode dependence comes from.
* :func:`added_mass` - frequency drop with particles: rigid (L0) and L1, and how
  much of the bed acts as rigid mass (below 1 g) at each resonance.

All functions share :func:`paper_setup` (the modal plate is built once).  Each result
states the acting cells and particle mass (docs/theory.md: explicit in every result).
"""

from dataclasses import dataclass, replace
import time

import numpy as np
import xarray as xr

from hcdamp.data import load_bare_modes, load_damping_table
from hcdamp.data.errors import InputError

#: Fill fractions of Table 5 with experimental values (the acceptance set).
EXPERIMENT_FILLS = (0.5, 0.75, 0.861)
#: The paper's cells per representative node: the node's cell and its six neighbours.
CELLS_PER_NODE = 7


@dataclass(frozen=True)
class Setup:
    """The paper's scene with its modal plate, built once and shared by the variants.

    Attributes
    ----------
    scene : dem.coupling.scene.Scene
        Centre patch (fill varied by the studies).
    plate : dem.plate.Plate
    modes : xarray.Dataset
        Retained modes (:func:`hcdamp.dem.coupling.modal.retained_modes`).
    n_side : int
        Representative points per patch side.
    phi_points, phi_sensors : numpy.ndarray
        ``(P, K)`` and ``(S, K)`` deflection rows, m/sqrt(kg).
    targets : list of int
        Positions of the four excited modes in `modes`.
    frequency_hz : numpy.ndarray
        Harmonic-balance lines, Hz.
    """

    scene: object
    plate: object
    modes: xr.Dataset
    n_side: int
    phi_points: np.ndarray
    phi_sensors: np.ndarray
    targets: list
    frequency_hz: np.ndarray


def paper_setup(mesh=None, n_side=None, f_lo_hz=100.0, f_hi_hz=1000.0, resolution_hz=0.5):
    """Build the paper's centre-patch scene and its modal plate once.

    Parameters
    ----------
    mesh : str, optional
        Plate mesh (default: the paper scene's, ``data/scenes/paper_centre.toml``).
    n_side : int, optional
        Representative points per patch side (default: the L1 default, 4).
    f_lo_hz, f_hi_hz, resolution_hz : float
        Harmonic-balance band and step, Hz (the four excited modes lie in 130-920 Hz).

    Returns
    -------
    Setup
    """
    from hcdamp.dem.coupling.harmonic import DEFAULT_POINTS_PER_SIDE, patch_points, target_modes
    from hcdamp.dem.coupling.modal import modal_plate, point_rows, sensor_rows
    from hcdamp.dem.coupling.scene import load_scene, validate_scene

    if not (0 < f_lo_hz < f_hi_hz and resolution_hz > 0):
        raise InputError("the band needs 0 < f_lo_hz < f_hi_hz and a positive resolution")
    scene = load_scene()
    if mesh is not None:
        scene = validate_scene(replace(scene, mesh=mesh))
    n_side = DEFAULT_POINTS_PER_SIDE if n_side is None else n_side
    plate, modes = modal_plate(scene)
    pts = patch_points(scene.patches, n_side)
    phi_p = point_rows(plate, modes, pts["x"].values, pts["y"].values)[:, 0, :]
    phi_s = sensor_rows(plate, modes, scene.sensor_table())
    targets = target_modes(modes, list(scene.excited_damping))
    f = np.arange(f_lo_hz, f_hi_hz + 1e-9, resolution_hz)
    return Setup(scene, plate, modes, int(n_side), phi_p, phi_s, targets, f)


def paper_literal_cells(node_spacing_m, patch_side_m=0.25, cells_per_node=CELLS_PER_NODE):
    """Cells acting on the plate if only the representative nodes' cells act (paper-literal).

    The paper applies at each representative node the forces of the node's cell and
    its six neighbours; with nodes on a square grid of pitch `node_spacing_m` inside
    the patch there are ``(patch_side_m / node_spacing_m)^2`` of them.

    Parameters
    ----------
    node_spacing_m : float or array_like
        Node pitch of the mesh in the patch, m (ANSYS smart size 3 on 1.4 x 1.3 m:
        roughly 25-50 mm).
    patch_side_m : float
        Patch side, m.
    cells_per_node : int
        Cells whose forces one node carries.

    Returns
    -------
    numpy.ndarray
        Acting cells (float).
    """
    s = np.asarray(node_spacing_m, float)
    if np.any(~np.isfinite(s)) or np.any(s <= 0) or np.any(s > patch_side_m):
        raise InputError("node spacing must be positive and no larger than the patch side (m)")
    return cells_per_node * (patch_side_m / s) ** 2


def l1_modes(setup, map_ds, acting_cells=None, base_accel_g=0.5, fill=None, return_solution=False):
    """L1 damping and frequency of the four excited modes with `acting_cells` cells acting.

    The patch's representative points keep their locations; their particle mass is
    scaled by ``acting_cells / cells`` (2400 in the paper), i.e. only that many cells
    (each behaving like the map's cell at the point's amplitude) load the plate.

    Parameters
    ----------
    setup : Setup
    map_ds : xarray.Dataset
        Describing-function map (its particles per cell set the mass per cell).
    acting_cells : float, optional
        Cells acting on the plate (default: all the patch's cells).  0 is the bare plate.
    base_accel_g : float
        Base acceleration amplitude, g.
    fill : float, optional
        Label only (default: the map's ``fill_fraction``).
    return_solution : bool
        Also return the :func:`hcdamp.dem.coupling.harmonic.harmonic_balance` solution (the
        virtual test's FRFs at the sensors, named as the scene's channels).

    Returns
    -------
    xarray.Dataset
        (with the solution as a second item if `return_solution`) Over ``mode``: ``frequency`` and ``rigid_frequency`` (Hz), ``damping_ratio``
        (linearised at resonance), ``cell_accel`` (g, largest at resonance),
        ``modal_mass_ratio`` (acting particle mass over the bare mode's modal mass,
        ``sum m_p phi_p^2``; for the near-degenerate (1,3) the loaded mode rearranges and
        this overstates its loading), ``kappa`` and ``mass_ratio`` (the cells' c_eq/(m w)
        and m_eq/m at the resonance line, weighted by ``m_p |a_p|^2``), ``rigid_share``
        (the same weights' share on cells below 1 g, a bed at rest), ``resolved``; attrs ``acting_cells``,
        ``acting_mass_kg``, ``cells_per_patch``, ``base_accel_g``, ``cpu_s``.
    """
    from hcdamp.dem.coupling.harmonic import equivalent_modes, harmonic_balance, patch_points

    t0 = time.process_time()
    patch = setup.scene.patches[0]
    cells = patch.cells if acting_cells is None else float(acting_cells)
    if not (np.isfinite(cells) and 0 <= cells <= patch.cells):
        raise InputError(f"acting cells must be in [0, {patch.cells}], got {acting_cells!r}")
    fill = float(map_ds.attrs["fill_fraction"]) if fill is None else float(fill)
    pts = patch_points([patch], setup.n_side)
    m_cell = float(map_ds.attrs["particle_mass_per_cell_kg"])
    per_point = np.full(pts.sizes["point"], cells / pts.sizes["point"])
    pts = pts.assign_coords(cells=("point", per_point), particle_mass_kg=("point", per_point * m_cell))
    sol = harmonic_balance(setup.modes, setup.phi_points, setup.phi_sensors, pts, [map_ds],
                           setup.frequency_hz, base_accel_g=base_accel_g,
                           sensor_names=list(setup.scene.sensor_table()["channel"].values))
    em = equivalent_modes(setup.modes, setup.phi_points, sol, setup.targets)
    f = sol["frequency"].values
    phi = setup.phi_points[:, setup.targets] ** 2  # (P, 4)
    mass = pts["particle_mass_kg"].values
    kap, mu, rigid = [], [], []
    for fr in em["frequency"].values:
        # weights m_p |a_p|^2 at the resonance line: the share of the kinetic energy each point's cells see
        i = int(np.argmin(np.abs(f - fr)))
        D, u = sol["dynamic_mass"].values[i], sol["cell_accel"].values[i]
        wm = mass * u**2
        tot = wm.sum()
        kap.append(float((-D.imag * u**2).sum() / tot) if tot > 0 else np.nan)
        mu.append(float((D.real * u**2).sum() / tot) if tot > 0 else np.nan)
        rigid.append(float(wm[u < 1.0].sum() / tot) if tot > 0 else np.nan)
    conv = bool(sol["converged"].values.all())
    out = xr.Dataset(
        {
            "frequency": ("mode", em["frequency"].values, {"units": "Hz"}),
            "rigid_frequency": ("mode", em["rigid_frequency"].values, {"units": "Hz"}),
            "damping_ratio": ("mode", em["damping_ratio"].values, {"units": "1"}),
            "cell_accel": ("mode", em["cell_accel"].values, {"units": "g"}),
            "modal_mass_ratio": ("mode", (phi * mass[:, None]).sum(axis=0),
                                 {"units": "1", "long_name": "acting particle modal mass / plate modal mass"}),
            "kappa": ("mode", np.array(kap), {"units": "1", "long_name": "c_eq/(m w) at resonance, energy-weighted"}),
            "mass_ratio": ("mode", np.array(mu), {"units": "1", "long_name": "m_eq/m at resonance, energy-weighted"}),
            "rigid_share": ("mode", np.array(rigid), {"units": "1",
                                                      "long_name": "energy-weighted share of acting mass below 1 g"}),
            "resolved": ("mode", em["resolved"].values & conv),
        },
        coords={"mode": em["mode"].values, "label": ("mode", em["label"].values)},
        attrs={"fill_fraction": fill, "acting_cells": cells, "acting_mass_kg": float(mass.sum()),
               "cells_per_patch": int(patch.cells), "base_accel_g": float(base_accel_g),
               "contact": str(map_ds.attrs.get("contact", "")), "cpu_s": time.process_time() - t0},
    )
    return (out, sol) if return_solution else out


def _paper_values(fills, labels):
    """Table 5 exp/comp over (fill, mode) for `labels` (NaN where the paper has none)."""
    t5 = load_damping_table()
    exp = np.full((len(fills), len(labels)), np.nan)
    comp = np.full_like(exp, np.nan)
    for a, fill in enumerate(fills):
        near = np.flatnonzero(np.abs(t5.fill_fraction.values - fill) < 1e-6)
        if near.size:
            row = t5.isel(fill_fraction=int(near[0]))
            for b, lab in enumerate(labels):
                hit = np.flatnonzero(row.label.values == lab)
                if hit.size:
                    exp[a, b], comp[a, b] = row.exp.values[hit[0]], row.comp.values[hit[0]]
    return exp, comp


def _maps_for(fills, maps):
    from hcdamp.dem.coupling.surrogate import load_map

    if maps is None:
        return [load_map(f) for f in fills]
    if len(maps) != len(fills):
        raise InputError(f"{len(fills)} fills need as many maps, got {len(maps)}")
    return list(maps)


def acting_cells_sweep(setup, fills=EXPERIMENT_FILLS, acting_cells=(0, 50, 100, 200, 400, 700, 1000, 1600, 2400),
                       maps=None, base_accel_g=0.5):
    """Variant 1: L1 with only `acting_cells` of the patch's cells loading the plate.

    Parameters
    ----------
    setup : Setup
    fills : sequence of float
        Fill fractions (each needs a map).
    acting_cells : sequence of float
        Cells acting, ascending, in [0, cells per patch]; 0 is the bare plate.
    maps : sequence of xarray.Dataset, optional
        One map per fill (default: :func:`hcdamp.dem.coupling.surrogate.load_map`).
    base_accel_g : float
        Base acceleration, g.

    Returns
    -------
    xarray.Dataset
        Over ``fill`` x ``acting_cells`` x ``mode``: the :func:`l1_modes` variables;
        coords ``acting_fraction`` (acting/patch cells) and ``acting_mass_kg``
        (fill, acting_cells); ``exp`` and ``comp`` (fill, mode) from Table 5;
        ``bare_damping`` (mode) from Table 3.
    """
    n = np.asarray(acting_cells, float)
    if n.ndim != 1 or n.size < 2 or np.any(np.diff(n) <= 0):
        raise InputError("acting cells must be at least two ascending numbers")
    fills = [float(f) for f in fills]
    maps = _maps_for(fills, maps)
    rows = [xr.concat([l1_modes(setup, m, c, base_accel_g, fill) for c in n], dim="acting_cells",
                      combine_attrs="drop_conflicts") for fill, m in zip(fills, maps)]
    ds = xr.concat(rows, dim="fill", combine_attrs="drop_conflicts")
    cells = setup.scene.patches[0].cells
    m_cell = np.array([float(m.attrs["particle_mass_per_cell_kg"]) for m in maps])
    return _annotate(ds.assign_coords(fill=fills, acting_cells=n), fills, m_cell, cells, base_accel_g)


def _annotate(ds, fills, m_cell, cells, base_accel_g):
    labels = list(ds["label"].values)
    exp, comp = _paper_values(fills, labels)
    t3 = load_bare_modes()
    bare = [float(t3.damping_ratio.values[list(t3.label.values).index(lab)]) for lab in labels]
    n = ds["acting_cells"].values
    ds = ds.assign_coords(acting_fraction=("acting_cells", n / cells),
                          acting_mass_kg=(("fill", "acting_cells"), m_cell[:, None] * n[None, :], {"units": "kg"}))
    ds["exp"] = (("fill", "mode"), exp, {"long_name": "Table 5 experiment"})
    ds["comp"] = (("fill", "mode"), comp, {"long_name": "Table 5 paper's DEM"})
    ds["bare_damping"] = ("mode", bare, {"long_name": "Table 3"})
    ds.attrs.update(cells_per_patch=int(cells), base_accel_g=float(base_accel_g))
    for k in ("acting_cells", "acting_mass_kg", "fill_fraction", "cpu_s"):
        ds.attrs.pop(k, None)
    return ds


def match_acting_cells(sweep, target="exp"):
    """Acting cells at which each mode's L1 damping equals the paper's value.

    Interpolates log(damping) linearly in acting cells between the first bracketing
    pair of the sweep (walking up from the fewest cells).

    Parameters
    ----------
    sweep : xarray.Dataset
        :func:`acting_cells_sweep` output.
    target : {"exp", "comp"}
        Table 5 column.

    Returns
    -------
    xarray.Dataset
        Over ``fill`` x ``mode``: ``acting_cells`` (NaN where the sweep never reaches the
        value: ``status`` says "below" - L1 damps less even with all cells - or
        "above" - more even with the fewest), ``acting_fraction``, ``acting_mass_kg``.
    """
    if target not in ("exp", "comp"):
        raise InputError(f"target must be exp or comp, got {target!r}")
    n = sweep["acting_cells"].values
    z = sweep["damping_ratio"].transpose("fill", "acting_cells", "mode").values
    ref = sweep[target].values
    out = np.full(ref.shape, np.nan)
    status = np.full(ref.shape, "", dtype=object)
    for a in range(ref.shape[0]):
        for b in range(ref.shape[1]):
            t = ref[a, b]
            if not np.isfinite(t):
                status[a, b] = "no value"
                continue
            d = np.log(z[a, :, b]) - np.log(t)
            hit = np.flatnonzero((d[:-1] <= 0) & (d[1:] > 0) | (d[:-1] >= 0) & (d[1:] < 0))
            if hit.size:
                i = hit[0]
                out[a, b] = n[i] + (n[i + 1] - n[i]) * d[i] / (d[i] - d[i + 1])
                status[a, b] = "match"
            else:
                status[a, b] = "above" if np.all(d > 0) else "below"
    cells = sweep.attrs["cells_per_patch"]
    m_per_cell = sweep["acting_mass_kg"].values[:, -1] / n[-1]
    return xr.Dataset(
        {"acting_cells": (("fill", "mode"), out), "acting_fraction": (("fill", "mode"), out / cells),
         "acting_mass_kg": (("fill", "mode"), out * m_per_cell[:, None], {"units": "kg"}),
         "status": (("fill", "mode"), status)},
        coords={"fill": sweep["fill"].values, "mode": sweep["mode"].values, "label": sweep["label"]},
        attrs={"target": target, "cells_per_patch": cells},
    )


def paper_error(ds, target="exp", over=("fill", "mode")):
    """Relative error of a variant's damping against Table 5, and its mean/max over cases.

    Parameters
    ----------
    ds : xarray.Dataset
        Any result here with ``damping_ratio`` and `target` (broadcast against each other).
    target : {"exp", "comp"}
    over : sequence of str
        Dims to reduce (those present); NaN targets (no paper value) are skipped.

    Returns
    -------
    xarray.Dataset
        ``error`` (relative, like ``damping_ratio``), ``mean_abs_error``, ``max_abs_error``
        (the remaining dims) and ``count`` (cases with a paper value).
    """
    if target not in ("exp", "comp"):
        raise InputError(f"target must be exp or comp, got {target!r}")
    err = ds["damping_ratio"] / ds[target] - 1.0
    dims = [d for d in over if d in err.dims]
    return xr.Dataset({"error": err, "mean_abs_error": abs(err).mean(dims, skipna=True),
                       "max_abs_error": abs(err).max(dims, skipna=True),
                       "count": err.notnull().sum(dims)}, attrs={"target": target})


def amplitude_sweep(setup, base_accel_g=(0.1, 0.25, 0.5, 1.0), fill=0.75, acting_cells=(None,), map_ds=None):
    """Variant 3: L1 damping vs base acceleration (the amplitude coupling).

    Parameters
    ----------
    setup : Setup
    base_accel_g : sequence of float
        Base amplitudes, g.
    fill : float
        Fill fraction.
    acting_cells : sequence
        Acting-cell counts to compare (None: all the patch's cells).
    map_ds : xarray.Dataset, optional
        Map (default: the shipped one for `fill`).

    Returns
    -------
    xarray.Dataset
        Over ``base_accel`` (g) x ``acting_cells`` x ``mode``: the :func:`l1_modes`
        variables, plus Table 5's ``exp``/``comp`` at `fill` (mode).
    """
    (m,) = _maps_for([fill], None if map_ds is None else [map_ds])
    cells = setup.scene.patches[0].cells
    n = [cells if c is None else float(c) for c in acting_cells]
    a = np.asarray(base_accel_g, float)
    if a.ndim != 1 or a.size == 0 or np.any(a <= 0):
        raise InputError("base accelerations must be positive (g)")
    ds = xr.concat([xr.concat([l1_modes(setup, m, c, float(g), fill) for c in n], dim="acting_cells",
                              combine_attrs="drop_conflicts") for g in a], dim="base_accel",
                   combine_attrs="drop_conflicts")
    ds = ds.assign_coords(base_accel=("base_accel", a, {"units": "g"}), acting_cells=n)
    exp, comp = _paper_values([fill], list(ds["label"].values))
    ds["exp"], ds["comp"] = ("mode", exp[0]), ("mode", comp[0])
    ds.attrs.update(fill_fraction=float(fill), cells_per_patch=int(cells))
    return ds


def contact_comparison(setup, maps, acting_cells=(None,), base_accel_g=0.5):
    """Variant 2: the same L1 case with maps of different contact models.

    Parameters
    ----------
    setup : Setup
    maps : dict of str to xarray.Dataset
        Name (e.g. "coulomb", "mindlin") -> map; all for the same fill.
    acting_cells : sequence
        Acting-cell counts (None: all cells).
    base_accel_g : float

    Returns
    -------
    xarray.Dataset
        Over ``contact`` x ``acting_cells`` x ``mode``: :func:`l1_modes` variables,
        Table 5's ``exp``/``comp`` at the maps' fill.
    """
    if not maps:
        raise InputError("contact comparison needs at least one map")
    fills = {round(float(m.attrs["fill_fraction"]), 6) for m in maps.values()}
    if len(fills) != 1:
        raise InputError(f"maps must share one fill fraction, got {sorted(fills)}")
    fill = fills.pop()
    cells = setup.scene.patches[0].cells
    n = [cells if c is None else float(c) for c in acting_cells]
    ds = xr.concat([xr.concat([l1_modes(setup, m, c, base_accel_g) for c in n], dim="acting_cells",
                              combine_attrs="drop_conflicts") for m in maps.values()], dim="contact",
                   combine_attrs="drop_conflicts")
    ds = ds.assign_coords(contact=list(maps), acting_cells=n)
    exp, comp = _paper_values([fill], list(ds["label"].values))
    ds["exp"], ds["comp"] = ("mode", exp[0]), ("mode", comp[0])
    ds.attrs.update(fill_fraction=fill, cells_per_patch=int(cells), base_accel_g=float(base_accel_g))
    return ds


def added_mass(setup, fills=EXPERIMENT_FILLS, maps=None, base_accel_g=0.5):
    """Variant 4: frequency drop with particles, rigid (L0) vs L1, and the rigid share of the bed.

    ``mu_rigid = (f_bare/f_L0)^2 - 1`` is the particles' modal mass fraction;
    ``mu_L1 = (f_bare/f_L1)^2 - 1`` the fraction that the L1 frequency says acts as
    mass; ``effective_share = mu_L1 / mu_rigid``.

    Parameters
    ----------
    setup : Setup
    fills : sequence of float
    maps : sequence of xarray.Dataset, optional
    base_accel_g : float

    Returns
    -------
    xarray.Dataset
        Over ``fill`` x ``mode``: ``bare_frequency`` (our plate, Hz), ``table3_frequency``,
        ``rigid_frequency`` (L0), ``frequency`` (L1), ``drop_rigid_percent``,
        ``drop_l1_percent``, ``mu_rigid``, ``mu_l1``, ``effective_share``, and the
        :func:`l1_modes` ``mass_ratio``, ``rigid_share``, ``cell_accel``.
    """
    fills = [float(f) for f in fills]
    rows = [l1_modes(setup, m, None, base_accel_g, f) for f, m in zip(fills, _maps_for(fills, maps))]
    ds = xr.concat(rows, dim="fill", combine_attrs="drop_conflicts").assign_coords(fill=fills)
    bare = setup.modes["frequency"].values[setup.targets]
    t3 = load_bare_modes()
    ds["bare_frequency"] = ("mode", bare, {"units": "Hz"})
    ds["table3_frequency"] = ("mode", [float(t3.frequency.values[list(t3.label.values).index(lab)])
                                       for lab in ds["label"].values], {"units": "Hz"})
    ds["drop_rigid_percent"] = 100 * (1 - ds["rigid_frequency"] / ds["bare_frequency"])
    ds["drop_l1_percent"] = 100 * (1 - ds["frequency"] / ds["bare_frequency"])
    ds["mu_rigid"] = (ds["bare_frequency"] / ds["rigid_frequency"]) ** 2 - 1
    ds["mu_l1"] = (ds["bare_frequency"] / ds["frequency"]) ** 2 - 1
    ds["effective_share"] = ds["mu_l1"] / ds["mu_rigid"]
    ds.attrs.update(base_accel_g=float(base_accel_g))
    for k in ("acting_cells", "acting_mass_kg", "fill_fraction", "cpu_s"):
        ds.attrs.pop(k, None)
    return ds


def frequency_independent_map(map_ds, reference_hz=None):
    """The map with every frequency column replaced by one column (default: the lowest).

    In the dimensionless form the describing function of a flying bed scales with
    ``g / w^2`` only, so a frequency-independent map is the bed without its own
    contact dynamics; the shipped maps depart from it at 500-1000 Hz below ~2 g, where
    the resting bed's soft Hertz contacts resonate and dissipate (kappa 0.4-1.1 at
    1000 Hz, ~0 at 125 Hz).  Used to test whether that high-frequency bed dissipation
    is what makes the matching acting mass mode-dependent.

    Parameters
    ----------
    map_ds : xarray.Dataset
        Describing-function map.
    reference_hz : float, optional
        Column to keep (a grid frequency of the map).

    Returns
    -------
    xarray.Dataset
        Same grid and attrs; ``contact`` says which column was kept.
    """
    freqs = map_ds["frequency"].values
    ref = float(freqs[0]) if reference_hz is None else float(reference_hz)
    if not np.any(np.isclose(freqs, ref)):
        raise InputError(f"reference frequency {ref:g} Hz is not a grid frequency of the map ({freqs.tolist()})")
    col = map_ds.sel(frequency=ref, method="nearest")
    out = map_ds.copy(deep=True)
    for name in ("mass_ratio", "damping_ratio", "mass_ratio_ci", "damping_ratio_ci"):
        out[name] = col[name].broadcast_like(map_ds[name]).transpose(*map_ds[name].dims)
    out.attrs["contact"] = f"{map_ds.attrs.get('contact', '')}, {ref:g} Hz column at all frequencies"
    return out


def constant_map(fill, mass_ratio, kappa, material="acrylic"):
    """A map with the same ``mass_ratio`` and ``damping_ratio`` (kappa) at every amplitude.

    A linear viscous bed: isolates the scaling of the acting mass from the amplitude
    coupling (used by the tests and as the "fixed kappa" reference).
    """
    from hcdamp.dem.coupling.surrogate import rigid_map

    if not (mass_ratio >= 0 and kappa >= 0):
        raise InputError("mass ratio and kappa must be >= 0")
    m = rigid_map(fill, material)
    m["mass_ratio"][:] = mass_ratio
    m["mass_ratio_ci"][:] = mass_ratio
    m["damping_ratio"][:] = kappa
    m["damping_ratio_ci"][:] = kappa
    m.attrs["contact"] = f"constant mu={mass_ratio:g} kappa={kappa:g}"
    return m


__all__ = [
    "CELLS_PER_NODE", "EXPERIMENT_FILLS", "Setup", "acting_cells_sweep", "added_mass", "amplitude_sweep",
    "constant_map", "contact_comparison", "frequency_independent_map", "l1_modes", "match_acting_cells", "paper_error", "paper_literal_cells",
    "paper_setup",
]
