"""Acceptance on the built-in MITC4 plate (dem.plate, 57x53): perturbed truth, 13 off-node sensors, 2% noise.

Truth (validation.studies.expansion_stability.perturbed_truth): G_xz -15%, G_yz +10%, face
and core densities +5%, and a local soft patch -- both core shear moduli -40% over a
100 x 100 mm box off-centre (element-wise properties of dem.plate.build_plate).  auto must
reach MAC >= 0.97 on (1,1), (3,1), (1,3), (3,3) on three layouts including the default;
forced EMS must flag every mode below MAC 0.9.  The mesh is 57x53 (24.6 mm elements) because
on 56x52 and 112x104 five of the default sensors (centre, quarter points) sit on nodes.
"""

import numpy as np
import pytest
import xarray as xr

from hcdamp.expansion.correlate import mac
from hcdamp.expansion.expand import expand
from hcdamp.expansion.femodes import fe_modes
from hcdamp.expansion.measured import measured_modes
from hcdamp.expansion.sensors import map_sensors
from hcdamp.validation.studies.expansion_stability import perturbed_truth

pytestmark = pytest.mark.slow

#: Soft patch of the truth: x, y ranges (m, plate frame) and the core shear factor.
PATCH = ((0.25, 0.35), (0.15, 0.25), 0.6)
MESH = "57x53"  # no default sensor on a node


def test_auto_on_builtin_plate_with_soft_patch(scenario, rng_seed):
    nominal, truth, ft, St = perturbed_truth(MESH, patch=PATCH)
    assert "shear_x" in truth.meta["element_scale"]
    half_l, half_w = nominal.props.length_m / 2, nominal.props.width_m / 2
    fe = fe_modes(nominal.fe, fmax_hz=2.0 * ft.max())
    for k, (name, xy) in enumerate(scenario["layouts"].items()):
        sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(13)], "x": ("channel", xy[:, 0]),
                                  "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * 13)})
        sm = map_sensors(nominal.fe.dofs, sens, outline=(-half_l, half_l, -half_w, half_w))
        assert np.all(np.diff(sm.C.tocsr().indptr) > 1)  # off-node: every reading mixes several DOFs
        phi = (sm.C @ St.T).T
        phi = phi + 0.02 * np.abs(phi).max(axis=1, keepdims=True) * np.random.default_rng(rng_seed(k)).standard_normal(phi.shape)
        md = measured_modes(ft, phi, sm.channels)
        auto = expand(nominal.fe, sm, md, method="auto", fe=fe)
        macs = np.diag(mac(auto.shape.values, St, truth.fe.M))
        assert macs.min() >= 0.97, (name, macs, auto.method_used.values)
        forced = expand(nominal.fe, sm, md, method="ems")
        fmacs = np.diag(mac(forced.shape.values, St, truth.fe.M))
        assert all(forced.warning.values[j] for j in np.flatnonzero(fmacs < 0.9)), (name, fmacs)
