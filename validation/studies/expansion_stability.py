"""Where EMS breaks: MAC of the expanded shape against the gap to the sensor-pinned spectrum.

The test structure is the FE plate with its stiffness scaled by s: its modes have the
model's shapes at ``sqrt(s)`` times the model's frequencies.  Sweeping s moves a mode's
measured frequency f from the model's f_k toward the nearest coupled pinned frequency
f_p above it (:func:`hcdamp.expansion.diagnostics.pinned_modes`), so the relative gap
``(f_p - f) / f`` (:func:`hcdamp.expansion.diagnostics.pinned_gap`) shrinks while the truth
(the model's shape phi_k) stays known exactly.  The measured shape is ``C phi_k`` with
white noise (fraction of its RMS); EMS (:func:`hcdamp.expansion.ems.ems`) expands it at f and
the map records the mass-weighted MAC against phi_k and whether
:func:`hcdamp.expansion.diagnostics.ems_warning` fires.  Its threshold
:data:`hcdamp.expansion.diagnostics.MIN_PINNED_GAP` is tested against this map
(tests/validation/studies/test_studies_stability.py).

:func:`threshold_study` is the study behind every threshold of :mod:`hcdamp.expansion.diagnostics`:
a perturbed plate (the test structure is *not* the FE model) measured at 13 sensors with noise on many layouts; :func:`derive_thresholds` extracts the separations
(tests/expansion/test_thresholds.py checks the code's thresholds against the committed
result of tests/bench/bench_expansion_thresholds.py).
"""

import time

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from hcdamp.data import load_plate, load_sensors
from hcdamp.data.errors import InputError
from hcdamp.expansion import diagnostics as dg
from hcdamp.expansion.constraint import eliminate
from hcdamp.expansion.correlate import mac
from hcdamp.expansion.ems import ems
from hcdamp.expansion.expand import FE_BAND, SEREP_REDUNDANCY, expand
from hcdamp.expansion.femodes import fe_modes
from hcdamp.expansion.measured import measured_modes
from hcdamp.expansion.sensors import map_sensors
from hcdamp.expansion.serep import basis_condition, serep

#: MAC below this: the expanded shape is not the mode (the warning must have fired).
MAC_BROKEN = 0.9


def builtin_layout(mesh="28x26"):
    """The built-in plate (:func:`hcdamp.dem.plate.build_plate`) and the paper's 13 sensors mapped on it.

    Returns
    -------
    (data.femodel.FEModel, expansion.sensors.SensorMap)
    """
    from hcdamp.dem.plate import build_plate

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
        ``warned`` (bool, :func:`hcdamp.expansion.diagnostics.ems_warning` fired); over mode
        ``fe_frequency`` and ``pinned_frequency`` (the f_p approached, Hz); attrs
        ``threshold`` (:data:`~hcdamp.expansion.diagnostics.MIN_PINNED_GAP`), settings, ``cpu_s``.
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


# --- Threshold study: the diagnostics' thresholds against a perturbed plate on many layouts ---

#: MAC of a trustworthy expansion (the acceptance level).
MAC_GOOD = 0.97
#: The four centre-antinode target modes of the study.
TARGETS = ("(1,1)", "(3,1)", "(1,3)", "(3,3)")


def study_layouts(n_random=8, seed=2026):
    """Sensor layouts of 13 points (m, plate frame): four structured ones and `n_random` random.

    ``default`` (data/sensors.csv), ``grid`` (4 x 3 + one near the centre), ``staggered``
    (rows of 5, 4, 4 offset by half a pitch), ``ring`` (an ellipse around an empty centre)
    and ``random0``... (uniform over the plate within 80 mm of the edges, one seed).

    Returns
    -------
    dict of str -> numpy.ndarray
        (13, 2) x, y per layout.
    """
    d = load_sensors()
    out = {"default": np.column_stack([d.x.values, d.y.values])}
    gx, gy = np.meshgrid([-0.5, -0.17, 0.17, 0.5], [-0.4, 0.0, 0.4])
    out["grid"] = np.vstack([np.column_stack([gx.ravel(), gy.ravel()]), [[0.02, 0.03]]])
    out["staggered"] = np.vstack([np.column_stack([np.linspace(-0.52, 0.52, 5), np.full(5, -0.38)]),
                                  np.column_stack([np.linspace(-0.39, 0.39, 4), np.full(4, 0.02)]),
                                  np.column_stack([np.linspace(-0.45, 0.45, 4), np.full(4, 0.4)])])
    t = 2 * np.pi * np.arange(13) / 13 + 0.1
    out["ring"] = np.column_stack([0.42 * np.cos(t), 0.38 * np.sin(t)])
    rng = np.random.default_rng(seed)
    for k in range(n_random):
        out[f"random{k}"] = rng.uniform([-0.62, -0.57], [0.62, 0.57], size=(13, 2))
    return out


def perturbed_truth(mesh="56x52", patch=None, gxz=0.85, gyz=1.10, density=1.05, targets=TARGETS, count=12):
    """Nominal built-in plate and the 'test structure': G_xz -15%, G_yz +10%, densities +5% by default.

    Parameters
    ----------
    mesh : str
    patch : (x_range_m, y_range_m, factor), optional
        A local soft patch on top: both core shear moduli times `factor` over the box
        (:func:`hcdamp.dem.plate.model.box_scale`).
    gxz, gyz, density : float
        Factors on the core shear moduli and on the face and core densities.
    targets : sequence of str
        (m,n) labels of the truth modes returned.
    count : int
        Truth modes solved (must include every target).

    Returns
    -------
    nominal, truth : dem.plate.Plate
    target_frequency : numpy.ndarray
        (n_targets,) truth frequencies of `targets`, Hz.
    target_shape : numpy.ndarray
        (n_targets, n_dofs) truth shapes (unit modal mass).
    """
    from hcdamp.dem.plate import build_plate, solve_modes
    from hcdamp.dem.plate.model import box_scale

    p0 = load_plate()
    props = load_plate(gxz_pa=gxz * p0.gxz_pa, gyz_pa=gyz * p0.gyz_pa,
                       face_density_kg_m3=density * p0.face_density_kg_m3,
                       core_density_kg_m3=density * p0.core_density_kg_m3)
    scale = None if patch is None else {k: box_scale(*patch) for k in ("shear_x", "shear_y")}
    nominal = build_plate(mesh=mesh)
    truth = build_plate(props=props, mesh=mesh, element_scale=scale)
    tm = solve_modes(truth, count)
    labels = list(tm["label"].values)
    missing = [t for t in targets if t not in labels]
    if missing:
        raise InputError(f"target modes {missing} are not among the truth's lowest {count} modes")
    idx = [labels.index(t) for t in targets]
    return nominal, truth, tm["frequency"].values[idx], tm["shape"].values[idx]


def _measure(nominal, xy, shapes, noise, rng):
    """Sensor map of a layout on the nominal plate and noisy readings (fraction of each shape's largest)."""
    half_l, half_w = nominal.props.length_m / 2, nominal.props.width_m / 2
    sens = xr.Dataset(coords={"channel": [f"{i + 1}Z" for i in range(len(xy))], "x": ("channel", xy[:, 0]),
                              "y": ("channel", xy[:, 1]), "direction": ("channel", ["+Z"] * len(xy))})
    smap = map_sensors(nominal.fe.dofs, sens, outline=(-half_l, half_l, -half_w, half_w))
    phi = np.asarray(smap.C @ shapes.T).T
    return smap, phi + noise * np.abs(phi).max(axis=1, keepdims=True) * rng.standard_normal(phi.shape)


def threshold_study(layouts=None, mesh="56x52", noise=0.02, serep_draws=4, seed=0, progress=None):
    """EMS, static, auto and SEREP against the truth of :func:`perturbed_truth` on many layouts.

    Per layout and target mode: forced EMS (MAC, noise gain, pinned gap, warned), static
    (MAC, f / f_pinned,1, warned), auto (method, MAC).  Per layout, SEREP on bases of the four
    FE modes nearest the targets plus 0..8 other FE modes below 2 x the highest target
    (`serep_draws` random choices per size), with cond_2(C Phi) and the MAC of each mode.

    Parameters
    ----------
    layouts : dict, optional
        Name -> (13, 2) sensor positions (m); :func:`study_layouts` by default.
    mesh : str
    noise : float
        Noise, fraction of each measured shape's largest reading.
    serep_draws : int
    seed : int
        Noise of layout k uses seed ``100 + k`` (+ `seed`), SEREP draws ``1000 + k`` (+ `seed`).
    progress : callable, optional

    Returns
    -------
    (xarray.Dataset, xarray.Dataset)
        Over ``case`` (layout x mode): ``layout``, ``target``, ``ems_mac``, ``noise_gain``,
        ``gap``, ``ems_warned``, ``static_mac``, ``static_ratio``, ``static_warned``,
        ``auto_method``, ``auto_mac``; over ``basis`` (SEREP): ``layout``, ``n_basis``,
        ``condition``, ``min_mac`` and ``mac(basis, target)``.  attrs: mesh, noise, cpu_s.
    """
    step = progress or (lambda label: None)
    t0 = time.process_time()
    layouts = study_layouts() if layouts is None else layouts
    nominal, truth, ft, St = perturbed_truth(mesh)
    fe = fe_modes(nominal.fe, fmax_hz=FE_BAND * ft.max())
    Phi = fe["shape"].values
    near = [int(np.argmax(np.abs(mac(Phi, s, nominal.fe.M)[:, 0]))) for s in St]
    others = np.setdiff1d(np.arange(Phi.shape[0]), near)
    rows, bases = [], []
    for k, (name, xy) in enumerate(layouts.items()):
        step(f"layout {name}")
        smap, phi_m = _measure(nominal, xy, St, noise, np.random.default_rng(seed + 100 + k))
        md = measured_modes(ft, phi_m, smap.channels)
        r = {m: expand(nominal.fe, smap, md, method=m, fe=fe) for m in ("ems", "auto", "static")}
        fp1 = r["ems"]["pinned_frequency"].values[r["ems"]["pinned_coupled"].values][0]
        macs = {m: np.diag(mac(r[m]["shape"].values, St, truth.fe.M)) for m in r}
        for i, t in enumerate(TARGETS):
            rows.append(dict(layout=name, target=t, ems_mac=macs["ems"][i],
                             noise_gain=float(r["ems"]["noise_gain"].values[i]), gap=float(r["ems"]["gap"].values[i]),
                             ems_warned=bool(r["ems"]["warning"].values[i]), static_mac=macs["static"][i],
                             static_ratio=float(ft[i] / fp1), static_warned=bool(r["static"]["warning"].values[i]),
                             auto_method=str(r["auto"]["method_used"].values[i]), auto_mac=macs["auto"][i]))
        Phi_s = np.asarray(smap.C @ Phi.T)
        rng = np.random.default_rng(seed + 1000 + k)
        for extra in range(0, len(xy) - len(near)):
            for _ in range(1 if extra == 0 else serep_draws):
                idx = near + [int(j) for j in rng.choice(others, extra, replace=False)]
                shapes, _, _ = serep(Phi[idx], smap.C, phi_m)
                bm = np.diag(mac(shapes, St, truth.fe.M))
                bases.append(dict(layout=name, n_basis=len(idx), condition=basis_condition(Phi_s[:, idx]),
                                  min_mac=float(bm.min()), mac=bm))
    cases = xr.Dataset({k: ("case", np.array([r[k] for r in rows])) for k in rows[0]},
                       coords={"case": np.arange(len(rows))})
    serep_ds = xr.Dataset({k: ("basis", np.array([b[k] for b in bases])) for k in ("layout", "n_basis", "condition",
                                                                                   "min_mac")},
                          coords={"basis": np.arange(len(bases)), "target": list(TARGETS)})
    serep_ds["mac"] = (("basis", "target"), np.array([b["mac"] for b in bases]))
    attrs = dict(mesh=mesh, noise=noise, n_layouts=len(layouts), n_sensors=13, cpu_s=time.process_time() - t0,
                 truth="G_xz -15%, G_yz +10%, densities +5%")
    cases.attrs.update(attrs)
    serep_ds.attrs.update(attrs)
    return cases, serep_ds


def derive_thresholds(cases, bases):
    """The separations the diagnostics' thresholds rest on, from :func:`threshold_study` data.

    Returns
    -------
    dict
        ``gap_poor_max``: largest |gap| of an EMS MAC < :data:`MAC_GOOD`; ``gap_good_min_mac``:
        smallest EMS MAC with |gap| >= MIN_PINNED_GAP; ``gain_needed``: largest noise-gain
        threshold that, with the gap, still flags every EMS MAC < :data:`MAC_BROKEN`
        (inf if the gap alone does); ``gain_good_max``: largest noise gain with EMS MAC >=
        MAC_GOOD and |gap| >= MIN_PINNED_GAP; ``static_safe_max_ratio``: largest f / f_pinned,1 up
        to which every static MAC >= 0.99, ``static_poor_min_ratio``: smallest with MAC < MAC_GOOD;
        ``cond_poor_min``: smallest cond_2 of a SEREP basis with fewer modes than sensors and a
        MAC < MAC_GOOD, ``cond_poor_min_auto`` the same over the bases the automatic choice
        could make (at most n_sensors / SEREP_REDUNDANCY modes); ``cond_good_max``: largest
        cond_2 of a basis below ``cond_poor_min``; counts ``missed`` (EMS MAC < MAC_BROKEN unwarned), ``false_alarms``
        (warned, MAC >= MAC_GOOD), ``auto_min_mac``.
    """
    mac_e, gap, gain = cases["ems_mac"].values, np.abs(cases["gap"].values), cases["noise_gain"].values
    warned = cases["ems_warned"].values
    poor, broken = mac_e < MAC_GOOD, mac_e < MAC_BROKEN
    outside = gap >= dg.MIN_PINNED_GAP
    missed_by_gap = broken & outside
    ratio, smac = cases["static_ratio"].values, cases["static_mac"].values
    cond, bmin = bases["condition"].values, bases["min_mac"].values
    nb, m = bases["n_basis"].values, cases.attrs["n_sensors"]
    poor_b = (nb < m) & (bmin < MAC_GOOD)
    cond_poor = cond[poor_b].min() if poor_b.any() else np.inf
    poor_auto = poor_b & (nb <= m // SEREP_REDUNDANCY)
    order = np.argsort(ratio)
    safe = np.minimum.accumulate(smac[order]) >= 0.99
    return {
        "gap_poor_max": float(gap[poor].max()) if poor.any() else 0.0,
        "gap_good_min_mac": float(mac_e[outside].min()),
        "gain_needed": float(gain[missed_by_gap].min()) if missed_by_gap.any() else np.inf,
        "gain_good_max": float(gain[outside & ~poor].max()),
        "static_safe_max_ratio": float(ratio[order][safe].max()) if safe.any() else 0.0,
        "static_poor_min_ratio": float(ratio[smac < MAC_GOOD].min()),
        "cond_poor_min": float(cond_poor),
        "cond_poor_min_auto": float(cond[poor_auto].min()) if poor_auto.any() else np.inf,
        "cond_good_max": float(cond[(nb < m) & (cond < cond_poor)].max()),
        "missed": int((broken & ~warned).sum()),
        "false_alarms": int((warned & ~poor).sum()),
        "auto_min_mac": float(cases["auto_mac"].values.min()),
        "n_cases": int(cases.sizes["case"]),
        "n_bases": int(bases.sizes["basis"]),
    }
