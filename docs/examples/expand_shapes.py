"""Expanding measured mode shapes onto the plate's FE mesh (EMS, SEREP, automatic choice).

The "measurement" is the FE model's own first modes read at the 13 default accelerometers
(``data/sensors.csv``) with 2 % noise, at frequencies 1 % off the model's (a test never agrees with
its model exactly).  Each method expands the 13 values back to every DOF of a coarse 28 x 26
mesh of the built-in plate; the MAC against the true FE shape says how well it worked, and the
diagnostics say when not to trust a result: the noise gain and the gap to the nearest frequency
of the plate with the sensor DOFs pinned (EMS is singular there).
"""

import numpy as np

from hcdamp.dem.plate import build_plate
from hcdamp.dem.plate.modes import solve_modes
from hcdamp.data import load_sensors
from hcdamp.expansion import expand, mac, map_sensors, measured_modes

plate = build_plate(mesh="28x26")
half_l, half_w = plate.props.length_m / 2, plate.props.width_m / 2
sensors = map_sensors(plate.fe.dofs, load_sensors(), outline=(-half_l, half_l, -half_w, half_w))
fe = solve_modes(plate, count=30)  # unit modal mass, labelled (m,n) by shape

# The four modes with a centre antinode, the ones base excitation drives.
picked = [k for k, label in enumerate(fe.label.values) if label in ("(1,1)", "(3,1)", "(1,3)", "(3,3)")]
true_shapes = fe.shape.values[picked]
rng = np.random.default_rng(0)
at_sensors = true_shapes @ sensors.C.T
at_sensors = at_sensors + 0.02 * at_sensors.std(axis=1, keepdims=True) * rng.standard_normal(at_sensors.shape)
measured = measured_modes(1.01 * fe.frequency.values[picked], at_sensors, sensors.channels)

print(f"{'mode':>6} {'f Hz':>7} {'method':>7} {'used':>7} {'MAC':>7} {'noise gain':>10} {'gap':>7}  warning")
for method in ("ems", "serep", "auto"):
    result = expand(plate.fe, sensors, measured, method=method, fe=fe)
    for i, k in enumerate(picked):
        m = float(mac(result.shape.values[i][None], true_shapes[i][None])[0, 0])
        print(f"{fe.label.values[k]:>6} {measured.frequency.values[i]:7.1f} {method:>7} "
              f"{str(result.method_used.values[i]):>7} {m:7.4f} {float(result.noise_gain.values[i]):10.3g} "
              f"{float(result.gap.values[i]):+7.3f}  {result.warning.values[i]}")
        if method == "auto":
            assert m > 0.97, (fe.label.values[k], m)
