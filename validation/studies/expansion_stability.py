"""Where EMS breaks: MAC of the expanded shape against the gap to the sensor-pinned spectrum.

The test structure is the FE plate with its stiffness scaled by s: its modes have the
model's shapes at ``sqrt(s)`` times the model's frequencies.  Sweeping s moves a mode's
measured frequency f from the model's f_k toward the nearest coupled pinned frequency
f_p above it (:func:`expansion.diagnostics.pinned_modes`), so the relative gap
``(f_p - f) / f`` (:func:`expansion.diagnostics.pinned_gap`) shrinks while the truth
(the model's shape phi_k) stays known exactly.  The measured shape is ``C phi_k`` with
white noise (fraction of its RMS); EMS (:func:`expansion.ems.ems`) expands it at f and
the map records the mass-weighted MAC against phi_k and whether
:func:`expansion.diagnostics.ems_warning` fires.  Its threshold
:data:`expansion.diagnostics.MIN_PINNED_GAP` is tested against this map
(tests/studies/test_studies_stability.py).
"""

import time

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from data import load_sensors
from data.errors import InputError
from expansion import diagnostics as dg
from expansion.constraint import eliminate
from expansion.correlate import mac
from expansion.ems import ems
from expansion.femodes import fe_modes
from expansion.sensors import map_sensors

#: MAC below this: the expanded shape is not the mode (the warning must have fired).
MAC_BROKEN = 0.9


def builtin_layout(mesh="28x26"):
    """The built-in plate (:func:`dem.plate.build_plate`) and the paper's 13 sensors mapped on it.

    Returns
    -------
    (data.femodel.FEModel, expansion.sensors.SensorMap)
    """
    from dem.plate import build_plate

    plate = build_plate(mesh=mesh)
    half_l, half_w = plate.props.length_m / 2, plate.props.width_m / 2
    return plate.fe, map_sensors(plate.fe.dofs, load_sensors(), outline=(-half_l, half_l, -half_w, half_w))


def pinned_gap_map(modes=(1, 2, 3, 4), n_gaps=10, min_gap=0.003, mesh="28x26", noise=0.02, seed=0, progress=None):
    """MAC of EMS against truth over the gap to the nearest pinned frequency above each mode.

    Parameters
    ----------
    modes : sequence of int
        FE mode numbers (1-based, ascending frequency) whose frequency is swept.
    n_gaps : int
        Gaps per mode, geometric from the mode's own gap (s = 1, no model error) to `min_gap`.
    min_gap : float
        Smallest relative gap (f_p - f)/f, > 0.
    mesh : str
        Built-in plate mesh.
    noise : float
        Measurement noise, fraction of the measured shape's RMS (one seed for all cases).
    seed : int
    progress : callable, optional
        Called with a label per mode.

    Returns
    -------
    xarray.Dataset
        Over (mode, step): ``frequency`` (measured, Hz), ``gap`` (1), ``stiffness_scale``
        (s = (f/f_k)^2), ``mac`` (1, mass-weighted, vs the model's shape), ``noise_gain``,
        ``warned`` (bool, :func:`expansion.diagnostics.ems_warning` fired); over mode
        ``fe_frequency`` and ``pinned_frequency`` (the f_p approached, Hz); attrs
        ``threshold`` (:data:`~expansion.diagnostics.MIN_PINNED_GAP`), settings, ``cpu_s``.
    """
    if not (n_gaps >= 2 and 0 < min_gap < 1 and len(modes) and all(int(k) == k and k >= 1 for k in modes)):
        raise InputError("the gap map needs mode numbers >= 1, at least 2 gaps and 0 < min_gap < 1")
    step = progress or (lambda label: None)
    t0 = time.process_time()
    modes = [int(k) for k in modes]
    fe, smap = builtin_layout(mesh)
    truth = fe_modes(fe, count=max(modes))
    elim = eliminate(fe.K, fe.M, smap.C)
    f_model = truth["frequency"].values[np.asarray(modes) - 1]
    pinned = dg.pinned_modes(fe, elim, 3.0 * f_model.max())
    fp_all = pinned["frequency"].values[pinned["coupled"].values]
    m_total = dg.total_mass(fe)
    rng = np.random.default_rng(seed)
    shape = (len(modes), n_gaps)
    out = {k: np.full(shape, np.nan) for k in ("frequency", "gap", "mac", "noise_gain")}
    warned = np.zeros(shape, bool)
    f_pinned = np.full(len(modes), np.nan)
    for i, (k, fk) in enumerate(zip(modes, f_model)):
        above = fp_all[fp_all > fk]
        if above.size == 0:
            raise InputError(f"no coupled pinned frequency above mode {k} ({fk:.1f} Hz) "
                             f"below {3 * f_model.max():.0f} Hz")
        f_pinned[i] = above[0]
        gaps = np.geomspace((above[0] - fk) / fk, min_gap, n_gaps)
        f = above[0] / (1 + gaps)
        phi = truth["shape"].values[k - 1]
        clean = np.asarray(smap.C @ phi)
        phi_m = clean + noise * np.sqrt(np.mean(clean ** 2)) * rng.standard_normal((n_gaps, clean.size))
        step(f"mode {k} ({fk:.1f} Hz) -> pinned {above[0]:.1f} Hz")
        shapes, transfers = ems(elim, f, phi_m)
        out["frequency"][i] = f
        out["gap"][i] = dg.pinned_gap(f, pinned)
        out["mac"][i] = mac(shapes, phi, fe.M)[:, 0]
        for j, T in enumerate(transfers):
            out["noise_gain"][i, j] = dg.noise_gain(T, fe.M, m_total)
            warned[i, j] = bool(dg.ems_warning(out["noise_gain"][i, j], out["gap"][i, j]))
    dims = ("mode", "step")
    return xr.Dataset(
        {"frequency": (dims, out["frequency"], {"units": "Hz"}),
         "gap": (dims, out["gap"], {"units": "1", "long_name": "(f_pinned - f)/f"}),
         "stiffness_scale": (dims, (out["frequency"] / f_model[:, None]) ** 2, {"units": "1"}),
         "mac": (dims, out["mac"], {"units": "1", "long_name": "mass-weighted MAC vs the model's shape"}),
         "noise_gain": (dims, out["noise_gain"], {"units": "1"}),
         "warned": (dims, warned),
         "fe_frequency": ("mode", f_model, {"units": "Hz"}),
         "pinned_frequency": ("mode", f_pinned, {"units": "Hz"})},
        coords={"mode": modes, "step": np.arange(n_gaps)},
        attrs={"threshold": dg.MIN_PINNED_GAP, "mac_broken": MAC_BROKEN, "mesh": mesh, "noise": noise, "seed": seed,
               "n_sensors": int(smap.C.shape[0]), "cpu_s": time.process_time() - t0},
    )


def pinned_gap_figure(ds):
    """MAC vs |gap| per mode; the warning threshold and MAC = 0.9 marked, warned cases hollow."""
    fig = Figure(figsize=(7.0, 4.6), layout="constrained")
    ax = fig.subplots()
    for i, k in enumerate(ds["mode"].values):
        g, m, w = (ds[v].values[i] for v in ("gap", "mac", "warned"))
        g = np.abs(g)
        label = f"mode {k} ({ds['fe_frequency'].values[i]:.0f} Hz -> {ds['pinned_frequency'].values[i]:.0f} Hz)"
        ax.plot(g, m, "-", color=f"C{i}", label=label)
        ax.scatter(g[~w], m[~w], color=f"C{i}", s=28)
        ax.scatter(g[w], m[w], facecolors="none", edgecolors=f"C{i}", s=40)
    ax.axvline(ds.attrs["threshold"], color="k", ls=":", lw=1,
               label=f"warning threshold |gap| = {ds.attrs['threshold']:g}")
    ax.axhline(ds.attrs["mac_broken"], color="grey", ls="--", lw=1, label=f"MAC = {ds.attrs['mac_broken']:g}")
    ax.set_xscale("log")
    ax.set_xlabel("relative gap to the nearest coupled pinned frequency |f_p - f| / f")
    ax.set_ylabel("MAC of the EMS shape vs truth")
    ax.set_title(f"EMS vs the pinned spectrum ({ds.attrs['mesh']} plate, {ds.attrs['n_sensors']} sensors, "
                 f"{ds.attrs['noise']:.0%} noise; hollow = warned)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return fig
