"""Describing-function maps: physics of the cell engine's first harmonic, files, loading, CLI."""

from dataclasses import asdict

import numpy as np
import pytest
import xarray as xr

from data.atomic import write_netcdf
from data.errors import InputError
from dem.coupling import surrogate
from dem.coupling.scene import G
from validation.cli import main


def test_resting_bed_is_rigid_mass(tiny_map):
    """Below 1 g the bed never leaves the floor: m_eq = m (within 5%) and almost no damping."""
    rest = tiny_map.sel(accel=0.5, frequency=125.0)
    assert abs(float(rest.mass_ratio) - 1.0) < 0.05
    assert float(rest.damping_ratio) < 0.05


def test_flying_bed_decouples_and_damps(tiny_map):
    """Above 2 g the bed is airborne most of the cycle: little mass, strong damping (DESIGN.md)."""
    fly = tiny_map.sel(accel=[3.0, 10.0])
    assert (fly.mass_ratio < 0.5).all()
    assert (fly.damping_ratio > 0.1).all()


def test_first_harmonic_damping_matches_wall_work(tiny_map):
    """Two independent measures of the dissipation: the walls' work and 1/2 c V^2 of the first harmonic.

    For sinusoidal wall motion only the first harmonic of the force does net work, so the two
    agree up to the change of the bed's stored energy over a block (< 10% here).
    """
    m = tiny_map.attrs["particle_mass_per_cell_kg"]
    a = tiny_map.accel * G
    w = 2 * np.pi * tiny_map.frequency
    from_harmonic = 0.5 * tiny_map.damping_ratio * m * w * (a / w) ** 2
    fly = tiny_map.accel > 1
    np.testing.assert_allclose(tiny_map.power.where(fly, drop=True), from_harmonic.where(fly, drop=True),
                               rtol=0.10)


def test_map_records_assumptions_and_cost(tiny_map):
    for key in ("assumptions", "particles_per_cell", "particle_mass_per_cell_kg", "particle_steps", "wall_time_s"):
        assert key in tiny_map.attrs
    assert tiny_map.attrs["particles_per_cell"] == 27
    lo, hi = tiny_map.damping_ratio_ci.sel(bound="lo"), tiny_map.damping_ratio_ci.sel(bound="hi")
    assert (lo <= tiny_map.damping_ratio).all() and (tiny_map.damping_ratio <= hi).all()


def test_load_order_cache_then_shipped(tiny_map, tmp_path, monkeypatch):
    monkeypatch.setenv("HCDAMP_CACHE", str(tmp_path))
    shipped = surrogate.load_map(0.75)  # nothing cached: the shipped map
    grid = {k[5:]: v for k, v in shipped.attrs.items() if k.startswith("grid_")}
    default = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(surrogate.DEFAULT_GRID).items()}
    assert {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in grid.items()} == default  # regenerated
    surrogate.write_map(tiny_map, tmp_path / "maps" / surrogate.map_filename(27))
    cached = surrogate.load_map(0.75)
    xr.testing.assert_allclose(cached.mass_ratio, tiny_map.mass_ratio)
    with pytest.raises(InputError, match="hcdamp surrogate build"):
        surrogate.load_map(0.75, contact="mindlin")


def test_shipped_maps_cover_the_paper_fills(tmp_path, monkeypatch):
    """Every fill of Table 5 has a shipped map; each is rigid at 0.3 g, 125 Hz (bed at rest)."""
    monkeypatch.setenv("HCDAMP_CACHE", str(tmp_path))
    for fill in surrogate.PAPER_FILLS:
        assert surrogate.shipped_map_path(surrogate.particles_per_cell(fill)) is not None, f"no map for F = {fill}"
        ds = surrogate.load_map(fill)
        assert ds.attrs["particles_per_cell"] == surrogate.particles_per_cell(fill)
        assert abs(float(ds.mass_ratio.sel(accel=0.3, frequency=125.0)) - 1.0) < 0.05


def test_read_map_rejects_other_files(tmp_path):
    bad = tmp_path / "x.h5"
    write_netcdf(xr.Dataset({"a": ("x", [1.0])}, attrs={"schema": "frf"}), bad)
    with pytest.raises(InputError, match="not a describing-function map"):
        surrogate.read_map(bad)
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5")
    with pytest.raises(InputError, match="not a readable HDF5 map"):
        surrogate.read_map(junk)


def test_grid_rejects_nonsense():
    with pytest.raises(InputError):
        surrogate.MapGrid(accel_g=(3.0, 1.0))
    with pytest.raises(InputError):
        surrogate.MapGrid(cells=1, blocks=1)
    with pytest.raises(InputError, match="fill fraction 0"):
        surrogate.build_map(0.0)


@pytest.mark.parametrize("argv", [
    ["surrogate", "build", "--fill", "1.5", "--quick"],
    ["surrogate", "build", "--fill", "0.5", "0.75", "--quick"],
    ["surrogate", "build", "--fill", "0.5", "--material", "steel", "--quick"],
    ["surrogate", "build", "--harmonics", "2", "--fill", "0.5", "0.75", "--quick"],
    ["surrogate", "build", "--harmonics", "2", "--fill", "0", "--quick"],
])
def test_cli_build_bad_input(argv, tmp_path, capsys):
    out = tmp_path / "m.h5"
    status = main(argv + ["-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and err[0].startswith("hcdamp: error:")
    assert not out.exists()


def test_cached_map_from_before_the_run_in_is_ignored(tiny_map, tmp_path, monkeypatch):
    monkeypatch.setenv("HCDAMP_CACHE", str(tmp_path))
    old = tiny_map.copy()
    old.attrs = {k: v for k, v in tiny_map.attrs.items() if not k.startswith("grid_run_in")}
    surrogate.write_map(old, tmp_path / "maps" / surrogate.map_filename(27))
    with pytest.warns(UserWarning, match="run in"):
        ds = surrogate.load_map(0.75)
    assert ds.attrs["grid_cells"] == surrogate.DEFAULT_GRID.cells  # the shipped map instead


@pytest.mark.slow
def test_run_in_makes_the_bed_stationary():
    """Near lift-off (500 Hz, 1.3 g) a poured bed's kappa keeps falling for ~100 cycles; after the
    run-in it stays put (BENCHMARKS.md, session 4, 8 packings: poured 0.75 -> 0.63, run in
    0.60 -> 0.58 from cycles 16-32 to 112-128; the s.e. of one block is 0.08-0.1, but the two
    blocks share their packings)."""
    from dataclasses import replace

    m_omega = 27 * surrogate.particle_mass_kg("acrylic") * 2 * np.pi * 500.0

    def drift(grid):
        ens = surrogate._settled_cells(27, "acrylic", "coulomb", grid, impact_speed=1.0)
        k = [float(surrogate._point((ens, 500.0, 1.3, replace(grid, discard_cycles=d)))["damping"].mean())
             for d in (16, 112)]
        return (k[0] - k[1]) / m_omega

    assert drift(replace(surrogate.DEFAULT_GRID, run_in_cycles=0)) > 0.08  # the poured bed still ages
    assert abs(drift(surrogate.DEFAULT_GRID)) < 0.05  # the run-in bed does not
