"""Modal plate: exact propagator, damping paired by label, Table 3 frequencies."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hcdamp.data import load_bare_modes
from hcdamp.dem.coupling.modal import modal_plate, propagator, retained_modes
from hcdamp.dem.coupling.scene import scene_from_dict
from hcdamp.dem.plate import build_plate


def test_propagator_matches_free_decay_and_forced_ode():
    w, z, dt = 2 * np.pi * 200.0, 0.02, 1e-4
    A, B = propagator([w], [z], dt)
    # free decay: analytic
    wd = w * np.sqrt(1 - z**2)
    t = dt * 50
    x = np.array([1.0, 0.0])
    for _ in range(50):
        x = A[0] @ x
    exact = np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t))
    assert x[0] == pytest.approx(exact, rel=1e-10)
    # constant force: ODE reference
    x = np.zeros(2)
    for _ in range(50):
        x = A[0] @ x + B[0] * 3.0
    ref = solve_ivp(lambda t, y: [y[1], 3.0 - 2 * z * w * y[1] - w**2 * y[0]], (0, t), [0, 0], rtol=1e-12, atol=1e-15)
    assert x[0] == pytest.approx(ref.y[0, -1], rel=1e-8)


def test_damping_paired_by_label_not_index():
    plate = build_plate(mesh="14x13")
    modes = retained_modes(plate, 1200.0, {"(1,1)": 0.05, "(3,1)": 0.04}, 0.015)
    labels = list(modes.label.values)
    z = dict(zip(labels, modes.damping_ratio.values))
    assert z["(1,1)"] == 0.05 and z["(3,1)"] == 0.04
    assert labels.index("(3,1)") > 1  # (2,1), (1,2) sit between: index pairing would be wrong
    assert z["(2,1)"] == 0.015


def test_missing_label_warns():
    plate = build_plate(mesh="14x13")
    with pytest.warns(UserWarning, match=r"no retained mode has label \(9,9\)"):
        retained_modes(plate, 400.0, {"(9,9)": 0.05}, 0.015)


def test_bare_plate_reproduces_table3_within_5_percent():
    scene = scene_from_dict({"excitation": {"duration_s": 1.0}})
    _, modes = modal_plate(scene)
    t3 = load_bare_modes()
    for label, f_test, z_test in zip(t3.label.values, t3.frequency.values, t3.damping_ratio.values):
        k = list(modes.label.values).index(label)
        assert modes.frequency.values[k] == pytest.approx(f_test, rel=0.05)
        assert modes.damping_ratio.values[k] == z_test
    assert modes.frequency.values[-1] <= 2000.0 < modes.frequency.values[-1] * 1.2
