"""Describing-function maps: physics of the cell engine's first harmonic, files, loading, CLI."""

from dataclasses import asdict

import numpy as np
import pytest
import xarray as xr

from hcdamp.data.atomic import write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling import surrogate
from hcdamp.dem.coupling.scene import G
from hcdamp.validation.cli import main


def test_resting_bed_is_rigid_mass(tiny_map):
    """Below 1 g the bed never leaves the floor: m_eq = m (within 5%) and almost no damping."""
    rest = tiny_map.sel(accel=0.5, frequency=125.0)
    assert abs(float(rest.mass_ratio) - 1.0) < 0.05
    assert float(rest.damping_ratio) < 0.05


def test_flying_bed_decouples_and_damps(tiny_map):
    """Above 2 g the bed is airborne most of the cycle: little mass, strong damping (docs/theory.md)."""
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


def kappa_per_cell(grid, discard_cycles, frequency_hz=500.0, accel_g=1.3, ens=None):
    """kappa (units of m omega) of each of the ``grid.cells`` cells over the ``grid.cycles``
    cycles after ``discard_cycles``, from the map's settled (and run-in, per `grid`) state."""
    from dataclasses import replace

    m_omega = 27 * surrogate.particle_mass_kg("acrylic") * 2 * np.pi * frequency_hz
    if ens is None:
        ens = surrogate._settled_cells(27, "acrylic", "coulomb", grid, impact_speed=1.0)
    res = surrogate._point((ens, frequency_hz, accel_g, replace(grid, discard_cycles=discard_cycles)))
    return res["damping"].reshape(grid.blocks, grid.cells).mean(axis=0) / m_omega


def kappa_drift_per_cell(grid, frequency_hz=500.0, accel_g=1.3, early=16, late=112):
    """Per-packing drift of kappa: (kappa over cycles ``early``..+16) - (kappa over ``late``..+16)
    of each of the ``grid.cells`` cells (units of m omega).  Each cell is its own random
    packing, so the cells are independent samples; the two blocks of one cell are paired."""
    ens = surrogate._settled_cells(27, "acrylic", "coulomb", grid, impact_speed=1.0)
    return (kappa_per_cell(grid, early, frequency_hz, accel_g, ens)
            - kappa_per_cell(grid, late, frequency_hz, accel_g, ens))


@pytest.mark.slow
@pytest.mark.long
def test_run_in_makes_the_bed_stationary(rng_seed):
    """Near lift-off (500 Hz, 1.3 g) a run-in bed's mean kappa stays put: an equivalence test on
    the mean over 16 packings of each packing's drift from cycles 16-32 to 112-128 (the cells
    are independent samples; the two blocks of one cell are paired; the map averages kappa
    over its cells, so the mean is the statistic that matters).  |mean| + t(0.995, 15) s.e.
    must stay below 0.25 m omega.

    Bound from the statistic's measured spread (docs/notes/2026-12-19-portable-tests.md):
    56 run-in packings (6 seeds) have drift 0.026 +/- 0.012 (s.e.), s.d. 0.088 with heavy tails
    (packings that rearrange jump by up to 0.47); resampling 16 of them, the left side has
    median 0.072, 99th percentile 0.21 and 99.9th percentile 0.25.  What this cannot do: tell a
    poured bed apart (its drift over these cycles is 0.022 +/- 0.025 over 40 packings, s.d. 0.16),
    so the former "poured drift > 0.08" (0.128 on one CPU, 0.079 on another: one chaotic sample)
    is not asserted."""
    from dataclasses import replace

    from scipy import stats

    drift = kappa_drift_per_cell(replace(surrogate.DEFAULT_GRID, cells=16, seed=rng_seed(0)))
    half = stats.t.ppf(0.995, drift.size - 1) * drift.std(ddof=1) / np.sqrt(drift.size)
    print(f"run-in drift over {drift.size} packings: {drift.mean():.4f} +/- {half:.4f} (99 %)")  # shown by -rP
    assert abs(drift.mean()) + half < 0.25, f"drift {drift.mean():.3f} +/- {half:.3f} (99 %)"
