"""EMS, SEREP, static and auto expansion: known answers and the places where each fails loudly."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.data.femodel import FEModel
from hcdamp.expansion.constraint import eliminate
from hcdamp.expansion.correlate import mac
from hcdamp.expansion.diagnostics import pinned_modes
from hcdamp.expansion.expand import expand
from hcdamp.expansion.measured import measured_modes, real_shapes
from hcdamp.expansion.serep import mdre


def _sensors(xy):
    xy = np.atleast_2d(xy)
    return xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(len(xy))], "x": ("channel", xy[:, 0]),
                              "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * len(xy))})


def _smap(model, xy):
    from hcdamp.expansion.sensors import map_sensors

    return map_sensors(model.dofs, _sensors(xy), outline=model.meta["outline_m"])


def _measure(smap, freq, shapes, noise=0.0, seed=0):
    phi = np.atleast_2d(smap.C @ np.atleast_2d(shapes).T).T
    if noise:
        phi = phi + noise * np.abs(phi).max(axis=1, keepdims=True) * np.random.default_rng(seed).standard_normal(phi.shape)
    return measured_modes(freq, phi, smap.channels)


def test_ems_reproduces_exact_modes_off_node(plate, scenario):
    """Exact FE data at the FE frequency: EMS returns the FE mode itself (off-node sensors)."""
    fe = scenario["nominal_modes"]
    sm = _smap(plate, scenario["layouts"]["random"])
    pick = [0, 3, 6]
    r = expand(plate, sm, _measure(sm, fe.frequency.values[pick], fe.shape.values[pick]), method="ems")
    for i, j in enumerate(pick):
        s, t = r.shape.values[i], fe.shape.values[j]
        assert np.linalg.norm(s - t) / np.linalg.norm(t) < 1e-7
    assert (r.method_used == "ems").all()


def test_ems_on_nodes_is_eq18(plate):
    """Sensors on nodes: EMS equals the paper's eq. 18 partition, solved directly."""
    uz = np.flatnonzero(plate.dofs.component.values == "UZ")[[40, 200, 333, 500, 610]]
    xy = np.column_stack([plate.dofs.x.values[uz], plate.dofs.y.values[uz]])
    sm = _smap(plate, xy)
    phi_m = np.array([[1.0, -0.4, 0.7, 0.2, -1.1]])
    f = 432.1
    r = expand(plate, sm, measured_modes([f], phi_m, sm.channels), method="ems")
    w2 = (2 * np.pi * f) ** 2
    u = np.setdiff1d(np.arange(plate.K.shape[0]), uz)
    Z = (plate.K - w2 * plate.M).tocsr()
    phi_u = -sla.spsolve(Z[u][:, u].tocsc(), Z[u][:, uz] @ phi_m[0])
    np.testing.assert_allclose(r.shape.values[0, u], phi_u, rtol=1e-8, atol=1e-12 * np.abs(phi_u).max())
    np.testing.assert_allclose(r.shape.values[0, uz], phi_m[0], rtol=1e-12)


def test_static_is_guyan(plate):
    uz = np.flatnonzero(plate.dofs.component.values == "UZ")[[40, 200, 333]]
    xy = np.column_stack([plate.dofs.x.values[uz], plate.dofs.y.values[uz]])
    sm = _smap(plate, xy)
    phi_m = np.array([[1.0, 0.5, -0.3]])
    r = expand(plate, sm, measured_modes([100.0], phi_m, sm.channels), method="static")
    u = np.setdiff1d(np.arange(plate.K.shape[0]), uz)
    K = plate.K.tocsr()
    phi_u = -sla.spsolve(K[u][:, u].tocsc(), K[u][:, uz] @ phi_m[0])
    np.testing.assert_allclose(r.shape.values[0, u], phi_u, rtol=1e-8, atol=1e-12 * np.abs(phi_u).max())


def test_auto_known_answer_three_layouts(scenario, rng_seed):
    """Perturbed truth, 2% noise, 13 off-node sensors: auto gives MAC >= 0.97 on the 4 target modes;
    forced EMS flags every mode it gets below MAC 0.9."""
    nominal, truth, tm = scenario["nominal"], scenario["truth"], scenario["truth_modes"]
    for name, xy in scenario["layouts"].items():
        sm_truth, sm = _smap(truth, xy), _smap(nominal, xy)
        md = _measure(sm_truth, tm.frequency.values, tm.shape.values, noise=0.02, seed=rng_seed(len(name)))
        auto = expand(nominal, sm, md, method="auto", fe=scenario["nominal_modes"])
        macs = np.diag(mac(auto.shape.values, tm.shape.values, truth.M))
        assert macs.min() >= 0.97, (name, macs, auto.method_used.values)
        forced = expand(nominal, sm, md, method="ems")
        fmacs = np.diag(mac(forced.shape.values, tm.shape.values, truth.M))
        for k in np.flatnonzero(fmacs < 0.9):
            assert forced.warning.values[k], (name, k, fmacs[k])


def test_ems_near_pinned_frequency_warns(plate, scenario):
    sm = _smap(plate, scenario["layouts"]["default"])
    pinned = pinned_modes(plate, eliminate(plate.K, plate.M, sm.C), 800.0)
    fp = float(pinned.frequency.values[pinned.coupled.values][0])
    md = measured_modes([fp * 1.002], np.ones((1, 13)), sm.channels)
    r = expand(plate, sm, md, method="ems")
    assert abs(r.gap.values[0]) < 0.003
    assert "pinned-structure frequency" in r.warning.values[0]
    assert r.noise_gain.values[0] > 10


def test_serep_with_as_many_modes_as_sensors_warns(plate, scenario):
    fe = scenario["nominal_modes"]
    sm = _smap(plate, scenario["layouts"]["default"])
    md = _measure(sm, fe.frequency.values[:2], fe.shape.values[:2])
    r = expand(plate, sm, md, method="serep", fe=fe, serep_basis=range(13))
    assert all("no redundancy" in w for w in r.warning.values)
    good = expand(plate, sm, md, method="serep", fe=fe, serep_basis=range(4))
    assert not any(good.warning.values)
    for i in range(2):  # exact data in the basis: recovered exactly
        assert mac(good.shape.values[i], fe.shape.values[i])[0, 0] > 1 - 1e-10


def test_static_expansion_of_high_modes_warns(plate, scenario):
    fe = scenario["nominal_modes"]
    sm = _smap(plate, scenario["layouts"]["default"])
    md = _measure(sm, fe.frequency.values[[0, 8]], fe.shape.values[[0, 8]])
    r = expand(plate, sm, md, method="static")
    assert r.warning.values[0] == ""
    assert "inertia neglected" in r.warning.values[1]
    assert mac(r.shape.values[0], fe.shape.values[0])[0, 0] > 0.99


def test_regularised_expansion_recovers_a_mode(plate, scenario):
    fe = scenario["nominal_modes"]
    sm = _smap(plate, scenario["layouts"]["default"])
    target = fe.shape.values[5] + 0.05 * fe.shape.values[8]  # a model error: mixed in a neighbour
    phi = sm.C @ target
    f = fe.frequency.values[5] * 1.03  # and 3% off in frequency
    shapes, misfit, _ = mdre(fe.frequency.values, fe.shape.values, sm.C, [f], phi[None], 0.01)
    assert misfit[0] == pytest.approx(0.01, rel=1e-3)  # discrepancy principle met
    assert mac(shapes[0], target, plate.M)[0, 0] > 0.99


def test_complex_shapes_made_real(rng_seed):
    rng = np.random.default_rng(rng_seed(3))
    re = rng.standard_normal((2, 13))
    z = re * np.exp(1j * 0.7)
    real, mpc = real_shapes(z)
    np.testing.assert_allclose(np.abs(real), np.abs(re), rtol=1e-12)
    np.testing.assert_allclose(mpc, 1.0, atol=1e-12)
    _, mpc2 = real_shapes(re + 1j * rng.standard_normal((2, 13)))
    assert np.all(mpc2 < 0.9)


def test_bad_input(plate, scenario):
    sm = _smap(plate, scenario["layouts"]["default"])
    with pytest.raises(InputError, match="> 0 Hz"):
        expand(plate, sm, measured_modes([0.0], np.ones((1, 13)), sm.channels))
    bad = measured_modes([100.0], np.ones((1, 13)), sm.channels[:12] + ["99Z"])
    with pytest.raises(InputError, match="not in the sensor table"):
        expand(plate, sm, bad)
    with pytest.raises(InputError, match="unknown expansion method"):
        expand(plate, sm, measured_modes([100.0], np.ones((1, 13)), sm.channels), method="magic")
    # positive diagonal but indefinite mass
    n = plate.K.shape[0]
    Mbad = plate.M + sp.diags([np.full(n - 3, 10.0)], [3]) + sp.diags([np.full(n - 3, 10.0)], [-3])
    with pytest.raises(InputError, match="positive definite"):
        expand(FEModel(Mbad, plate.K, plate.dofs, plate.meta), sm, measured_modes([100.0], np.ones((1, 13)), sm.channels))
    with pytest.raises(InputError, match="not symmetric"):
        FEModel(plate.M + sp.eye(n, n, 1), plate.K, plate.dofs)
    with pytest.raises(InputError, match="DOF table"):
        FEModel(plate.M[:-1, :-1], plate.K[:-1, :-1], plate.dofs)


def test_pinned_spectrum_is_constrained_and_interlaces(plate, scenario):
    """Pinned modes satisfy C phi = 0, and f_k <= f_k,pinned <= f_(k+m) (Cauchy interlacing)."""
    sm = _smap(plate, scenario["layouts"]["random"])
    el = eliminate(plate.K, plate.M, sm.C)
    pinned = pinned_modes(plate, el, 1500.0)
    free = scenario["nominal_modes"].frequency.values
    fp = pinned.frequency.values
    m = sm.C.shape[0]
    for k in range(min(fp.size, free.size - m)):
        assert free[k] <= fp[k] * (1 + 1e-9) and fp[k] <= free[k + m] * (1 + 1e-9)
    from hcdamp.expansion.femodes import eigs_below

    _, psi = eigs_below(el.K_r, el.M_r, 600.0)
    phi = el.Q @ psi
    assert np.abs(sm.C @ phi).max() < 1e-12 * np.abs(phi).max()
    assert pinned.coupled.values.all()  # a random layout sits on no nodal line


def test_pinned_modes_on_nodal_lines_are_not_coupled(plate, scenario, labels_of):
    """Sensors on y = 0: the free (m,2) modes are pinned modes without reaction -- not 'coupled'."""
    sm = _smap(plate, np.column_stack([np.linspace(-0.5, 0.5, 5), np.zeros(5)]))
    pinned = pinned_modes(plate, eliminate(plate.K, plate.M, sm.C), 700.0)
    fe = scenario["nominal_modes"]
    f12 = fe.frequency.values[labels_of(fe.shape.values, plate.dofs).index("(1,2)")]
    uncoupled = pinned.frequency.values[~pinned.coupled.values]
    assert np.min(np.abs(uncoupled - f12)) < 1e-6 * f12
    assert pinned.coupled.values.any()  # and the others are coupled
    # the gap ignores the uncoupled pinned mode sitting exactly on the (1,2) frequency
    from hcdamp.expansion.diagnostics import pinned_gap

    assert abs(pinned_gap([f12], pinned)[0]) > 0.01


def test_auto_falls_back_to_regularised_when_serep_is_unhealthy(scenario, monkeypatch, rng_seed):
    """With SEREP declared unhealthy, auto uses the minimum-dynamic-residual expansion and says so."""
    import hcdamp.expansion.diagnostics as dg

    monkeypatch.setattr(dg, "serep_warning", lambda cond, k, m: "SEREP cannot be trusted: test.")
    nominal, truth, tm = scenario["nominal"], scenario["truth"], scenario["truth_modes"]
    xy = scenario["layouts"]["default"]
    md = _measure(_smap(truth, xy), tm.frequency.values, tm.shape.values, noise=0.02, seed=rng_seed(5))
    r = expand(nominal, _smap(nominal, xy), md, method="auto", fe=scenario["nominal_modes"])
    reg = np.flatnonzero(r.method_used.values == "regularised")
    assert reg.size >= 1 and all("minimum dynamic residual" in r.reason.values[i] for i in reg)
    macs = np.diag(mac(r.shape.values, tm.shape.values, truth.M))
    assert macs[reg].min() > 0.95, macs


def test_ems_without_transfers_matches(plate, scenario):
    from hcdamp.expansion.ems import ems

    fe = scenario["nominal_modes"]
    sm = _smap(plate, scenario["layouts"]["grid"])
    el = eliminate(plate.K, plate.M, sm.C)
    phi = np.array([[0.3, -1.0] + [0.5] * 11, [1.0] * 13])
    a, Ts = ems(el, [fe.frequency.values[1] * 1.01, 700.0], phi)
    b, none = ems(el, [fe.frequency.values[1] * 1.01, 700.0], phi, transfers=False)
    assert none == [] and len(Ts) == 2
    np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12 * np.abs(a).max())
    np.testing.assert_allclose(sm.C @ b.T, phi.T, rtol=1e-10)
