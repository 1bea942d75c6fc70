"""Speed versus accuracy of the expansion methods: MAC error against CPU time.

The test structure is the built-in coarse plate with its stiffness scaled by
``(1 + shift)^2`` (its modes are the model's shapes at ``1 + shift`` times the model's
frequencies: a uniform model error), measured by the paper's 13 sensors with white noise.
Each method of :func:`hcdamp.expansion.expand.expand` expands the first `n_modes` modes; a case's
cost is the CPU time of that call (pinned spectrum, FE modes for SEREP included), its
error ``1 - MAC`` (mass-weighted, against the model's shape) averaged over the modes.
"""

import time
import warnings

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from hcdamp.expansion.correlate import mac
from hcdamp.expansion.expand import METHODS, expand
from hcdamp.expansion.femodes import fe_modes
from hcdamp.expansion.measured import measured_modes
from hcdamp.validation.report.figures import mark_pareto, pareto_front
from hcdamp.validation.studies.expansion_stability import builtin_layout


def expansion_tradeoff(methods=METHODS, n_modes=6, mesh="28x26", shift=0.02, noise=0.02, seed=0, repeats=3):
    """MAC error and CPU time of each expansion method on the built-in plate.

    Parameters
    ----------
    methods : sequence of str
        :data:`hcdamp.expansion.expand.METHODS` entries.
    n_modes : int
        Lowest FE modes measured.
    mesh : str
    shift : float
        Relative frequency error of the test structure (uniform stiffness scale).
    noise : float
        Noise, fraction of each measured shape's RMS.
    seed : int
    repeats : int
        CPU time is the median of this many calls.

    Returns
    -------
    xarray.Dataset
        Over ``method``: ``cpu_s`` (s), ``mac_error`` (mean 1 - MAC), ``min_mac``,
        ``warnings`` (modes warned), ``used`` (methods actually used, comma-joined),
        ``pareto`` (bool); attrs the settings.
    """
    fe, smap = builtin_layout(mesh)
    truth = fe_modes(fe, count=n_modes)
    phi = truth["shape"].values
    clean = np.asarray(smap.C @ phi.T).T
    rng = np.random.default_rng(seed)
    meas = clean + noise * np.sqrt(np.mean(clean ** 2, axis=1, keepdims=True)) * rng.standard_normal(clean.shape)
    modes = measured_modes(truth["frequency"].values * (1 + shift), meas, smap.channels)
    cpu, err, low, warned, used = [], [], [], [], []
    for m in methods:
        times = []
        for _ in range(repeats):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t = time.process_time()
                out = expand(fe, smap, modes, method=m, noise=max(noise, 1e-3))
                times.append(time.process_time() - t)
        macs = np.diag(mac(out["shape"].values, phi, fe.M))
        cpu.append(float(np.median(times)))
        err.append(float(np.mean(1 - macs)))
        low.append(float(macs.min()))
        warned.append(int(sum(bool(w) for w in out["warning"].values)))
        used.append(",".join(dict.fromkeys(str(u) for u in out["method_used"].values)))
    front = np.zeros(len(methods), bool)
    front[pareto_front(cpu, err)] = True
    return xr.Dataset(
        {"cpu_s": ("method", cpu, {"units": "s"}), "mac_error": ("method", err, {"units": "1"}),
         "min_mac": ("method", low), "warnings": ("method", warned), "used": ("method", used),
         "pareto": ("method", front)},
        coords={"method": list(methods)},
        attrs={"mesh": mesh, "n_modes": n_modes, "shift": shift, "noise": noise, "seed": seed, "repeats": repeats,
               "n_sensors": int(smap.C.shape[0])},
    )


def expansion_tradeoff_figure(ds):
    """CPU time vs mean 1 - MAC per method, Pareto front marked."""
    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    ax = fig.subplots()
    cpu, err = ds["cpu_s"].values, ds["mac_error"].values
    for i, m in enumerate(ds["method"].values):
        ax.scatter(cpu[i], err[i], color=f"C{i}", s=50, label=f"{m} (used: {ds['used'].values[i]})")
    mark_pareto(ax, cpu, err, ds["pareto"].values)
    ax.set_xlabel("CPU time of expand() (s)")
    ax.set_ylabel(f"mean 1 - MAC over {ds.attrs['n_modes']} modes")
    ax.set_title(f"Expansion speed vs accuracy ({ds.attrs['mesh']} plate, {ds.attrs['shift']:+.0%} frequency error, "
                 f"{ds.attrs['noise']:.0%} noise)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return fig
