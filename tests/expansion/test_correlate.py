"""Correlation and sensor placement: known answers and flagged layouts."""

import numpy as np
import pytest
import xarray as xr

from hcdamp.data import load_sensors
from hcdamp.data.errors import InputError
from hcdamp.expansion.correlate import comac, correlate, mac, pair_modes
from hcdamp.expansion.placement import check_layout, effective_independence
from hcdamp.expansion.sensors import map_sensors


def test_mac_known_values():
    a = np.array([[1.0, 0.0], [1.0, 1.0]])
    np.testing.assert_allclose(mac(a, a), [[1.0, 0.5], [0.5, 1.0]])
    np.testing.assert_allclose(mac(a, -3 * a * (1 + 0j)), mac(a, a))  # scale and sign invariant
    with pytest.raises(InputError):
        mac(a, np.ones((1, 3)))


def test_pairing_is_one_to_one_by_shape_within_window():
    # FE order swapped relative to test, and one FE mode far off in frequency
    M = np.array([[0.1, 0.95, 0.0], [0.9, 0.2, 0.0], [0.0, 0.0, 0.99]])
    pair = pair_modes(M, [100.0, 200.0, 300.0], [205.0, 98.0, 900.0], window=0.2)
    assert pair.tolist() == [1, 0, -1]


def test_correlate_fe_against_itself(plate, scenario):
    fe = scenario["nominal_modes"].isel(mode=slice(0, 8))
    sm = map_sensors(plate.dofs, load_sensors(), outline=plate.meta["outline_m"])
    at_s = (sm.C @ fe.shape.values.T).T
    ds = correlate(fe.frequency.values, at_s, fe.frequency.values, at_s, sm.channels,
                   expanded=fe.shape.values, fe_shape_full=fe.shape.values, M=plate.M)
    assert ds.pair.values.tolist() == list(range(8))
    np.testing.assert_allclose(ds.delta_f_pct, 0.0, atol=1e-12)
    np.testing.assert_allclose(ds.comac, 1.0, rtol=1e-12)
    np.testing.assert_allclose(ds.orthogonality, np.eye(8), atol=1e-8)  # FE modes are M-orthogonal
    np.testing.assert_allclose(np.diag(ds.mac_expanded), 1.0, rtol=1e-12)


def test_comac_finds_the_bad_channel(rng_seed):
    rng = np.random.default_rng(rng_seed(0))
    a = rng.standard_normal((4, 6))
    b = a.copy()
    b[:, 2] = rng.standard_normal(4)
    c = comac(a, b)
    assert np.argmin(c) == 2 and np.delete(c, 2) == pytest.approx(1.0)


def test_effective_independence_beats_random_layouts(rng_seed):
    x = np.linspace(0, 1, 41)[1:-1]
    Phi = np.column_stack([np.sin(k * np.pi * x) for k in (1, 2, 3)])
    keep = effective_independence(Phi, 5)
    det = np.linalg.det(Phi[keep].T @ Phi[keep])
    rng = np.random.default_rng(rng_seed(1))
    others = [np.linalg.det(Phi[s].T @ Phi[s]) for s in (rng.choice(x.size, 5, replace=False) for _ in range(200))]
    assert det >= np.max(others)
    with pytest.raises(InputError):
        effective_independence(Phi, 2)


def test_layout_on_a_nodal_line_is_flagged(plate, scenario, labels_of):
    fe = scenario["nominal_modes"]
    lab = labels_of(fe.shape.values, plate.dofs)
    pick = [lab.index("(1,1)"), lab.index("(1,2)"), lab.index("(3,1)")]
    rms = np.sqrt(np.mean(fe.shape.values[pick][:, plate.dofs.component.values == "UZ"] ** 2, axis=1))
    xs = np.linspace(-0.5, 0.5, 6)  # all sensors on y = 0: the nodal line of (1,2)
    line = xr.Dataset(coords={"channel": [f"{i}" for i in range(6)], "x": ("channel", xs), "y": ("channel", 0 * xs),
                              "direction": ("channel", ["+Z"] * 6)})
    sm = map_sensors(plate.dofs, line)
    res = check_layout((sm.C @ fe.shape.values[pick].T).T, rms, labels=["(1,1)", "(1,2)", "(3,1)"])
    assert res.attrs["ok"] == 0 and "hardly see mode (1,2)" in str(res.flag.values[1])
    assert res.attrs["rank"] == 2
    sm2 = map_sensors(plate.dofs, load_sensors(), outline=plate.meta["outline_m"])
    good = check_layout((sm2.C @ fe.shape.values[pick].T).T, rms)
    assert good.attrs["ok"] == 1 and good.attrs["rank"] == 3


def test_correlate_comac_ignores_each_modes_normalisation_and_sign(rng_seed):
    """Test shapes are scaled to unit maximum, FE shapes mass-normalised, signs arbitrary: the COMAC of
    correlate() must not depend on that (it was 0.003-0.93 over the channels of this case with seed 3, no bad sensor)."""
    rng = np.random.default_rng(rng_seed(3))
    fe = rng.standard_normal((4, 9))  # (mode, sensor)
    test = fe * np.array([[-2.0], [0.5], [-7.0], [1.3]])  # the same shapes, other scale and sign per mode
    f = np.array([100.0, 200.0, 300.0, 400.0])
    ds = correlate(f, test, f, fe, [f"{i}Z" for i in range(9)])
    assert ds.pair.values.tolist() == [0, 1, 2, 3]
    np.testing.assert_allclose(ds.comac, 1.0, rtol=1e-12)
    bad = test.copy()
    bad[:, 4] = rng.standard_normal(4)  # one sensor gives nonsense
    c = correlate(f, bad, f, fe, [f"{i}Z" for i in range(9)]).comac.values
    assert np.argmin(c) == 4 and np.delete(c, 4).min() > 0.8 > c[4]
