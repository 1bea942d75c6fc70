"""FRFs and damping ratios from a synthetic shaker recording.

A base-excited model of the paper's plate (its four excited modes at the Table 3 frequencies and
damping ratios, plus weakly excited neighbours) is swept from 100 to 1000 Hz and sampled at
12.8 kHz with 1 % noise.  The recording goes through the same steps as a real test: Welch
transmissibility FRFs against the base channel (Hann window, 0.5 Hz lines), then LSCF and
half-power identification.  The identified damping ratios are printed beside the true ones.
"""

import numpy as np

from hcdamp.ema import estimate_frf
from hcdamp.ema.modal import identify
from hcdamp.ema.synth import default_modes, simulate_sweep

truth = default_modes()
excited = truth.where(truth.label.isin(["(1,1)", "(3,1)", "(1,3)", "(3,3)"]), drop=True)
recording = simulate_sweep(truth, duration=40.0, f0=100.0, f1=1000.0, noise=0.01, seed=1)
frf = estimate_frf(recording, reference="base", resolution=0.5)

print(f"{'true f Hz':>10} {'true zeta':>10} {'method':>11} {'f Hz':>9} {'zeta':>8} {'95% interval':>18}")
for method in ("lscf", "half-power"):
    modes = identify(frf, method=method, band=(120.0, 950.0))
    for f_true, z_true in zip(excited.frequency.values, excited.damping_ratio.values):
        k = int(np.argmin(abs(modes.frequency.values - f_true)))
        f, z = modes.frequency.values[k], modes.damping_ratio.values[k]
        lo, hi = modes.damping_ratio_ci.values[k]
        print(f"{f_true:10.1f} {z_true:10.4f} {method:>11} {f:9.2f} {z:8.4f}   [{lo:.4f}, {hi:.4f}]")
        assert abs(f / f_true - 1) < 0.005 and abs(z / z_true - 1) < 0.05, (method, f_true)
