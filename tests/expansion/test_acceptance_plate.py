"""Acceptance on the built-in MITC4 plate (dem.plate, 56x52): perturbed truth, 13 off-node sensors, 2% noise.

Truth: G_xz -15%, G_yz +10%, face and core densities +5% (dem.plate has no element-wise
properties yet, so the local soft patch of the known-answer test lives in test_expansion.py on
the test plate).  auto must reach MAC >= 0.97 on (1,1), (3,1), (1,3), (3,3) on three layouts
including the default; forced EMS must flag every mode below MAC 0.9.
"""

import numpy as np
import pytest
import xarray as xr

from data import load_plate
from expansion.correlate import mac
from expansion.expand import expand
from expansion.femodes import fe_modes
from expansion.measured import measured_modes
from expansion.sensors import map_sensors

pytestmark = pytest.mark.slow


def test_auto_on_builtin_plate(scenario):
    from dem.plate import build_plate, solve_modes

    p0 = load_plate()
    nominal = build_plate(mesh="56x52")
    truth = build_plate(props=load_plate(gxz_pa=0.85 * p0.gxz_pa, gyz_pa=1.10 * p0.gyz_pa,
                                         face_density_kg_m3=1.05 * p0.face_density_kg_m3,
                                         core_density_kg_m3=1.05 * p0.core_density_kg_m3), mesh="56x52")
    tm = solve_modes(truth, 12)
    idx = [list(tm.label.values).index(t) for t in scenario["targets"]]
    ft, St = tm.frequency.values[idx], tm.shape.values[idx]
    outline = (-p0.length_m / 2, p0.length_m / 2, -p0.width_m / 2, p0.width_m / 2)
    fe = fe_modes(nominal.fe, fmax_hz=2.0 * ft.max())
    for k, (name, xy) in enumerate(scenario["layouts"].items()):
        sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(13)], "x": ("channel", xy[:, 0]),
                                  "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * 13)})
        sm = map_sensors(nominal.fe.dofs, sens, outline=outline)
        phi = (sm.C @ St.T).T
        phi = phi + 0.02 * np.abs(phi).max(axis=1, keepdims=True) * np.random.default_rng(k).standard_normal(phi.shape)
        md = measured_modes(ft, phi, sm.channels)
        auto = expand(nominal.fe, sm, md, method="auto", fe=fe)
        macs = np.diag(mac(auto.shape.values, St, truth.fe.M))
        assert macs.min() >= 0.97, (name, macs, auto.method_used.values)
        forced = expand(nominal.fe, sm, md, method="ems")
        fmacs = np.diag(mac(forced.shape.values, St, truth.fe.M))
        assert all(forced.warning.values[j] for j in np.flatnonzero(fmacs < 0.9)), (name, fmacs)
