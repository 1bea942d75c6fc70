"""Parameter studies on dask.distributed, and the L1 comparison with the paper's Table 5.

A sweep is the product of fill fractions x patch layouts (x fidelity) applied to a base
scene.  Each case runs as one dask task (a ``LocalCluster`` of 2 single-threaded worker
processes by default, or the scheduler at ``--scheduler ADDRESS``) and writes its own
NetCDF file atomically; a case whose file exists and is complete (same scene identity)
is skipped, so a killed sweep resumes where it stopped.  The case files are combined
into one xarray Dataset over ``case`` (modal frequency and damping of the excited
modes, the particle mass acting on the plate, cost).

Every case's damping is like for like, as ``hcdamp simulate --json``'s
(:func:`hcdamp.validation.likeforlike.like_for_like_run`: the one identification protocol
of :mod:`hcdamp.ema.protocol` on the case's FRFs at the sensors, and the bare plate for the
peak-equivalent damping): per mode ``damping_by_estimator`` (mode x estimator: half-power,
circle, LSCF, linearised), ``identification_spread`` (and relative), ``zeta_peak_equivalent``
at the ``peak_sensor``, and the case attr ``likeforlike_json`` with every key of
``hcdamp simulate --json``'s modes.  ``damping_ratio`` is the half-power value (the source
paper's method; NaN when it failed, with ``ema_note``), or in ``sweep.nc`` the estimator that
:func:`combine_cases` is asked for (``hcdamp sweep --estimator``); L1 keeps the harmonic-balance
solution's own linearised value as ``damping_ratio_hb``.  The level ``L1-2h`` is L1 with
the cells' second harmonic.
"""

import hashlib
import itertools
import json
import math
import time
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from hcdamp.data import load_bare_modes, load_damping_table
from hcdamp.data.atomic import write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.data.jsonio import dumps as _json_dumps

#: Levels of a sweep: the simulator's, "L1-2h", L1 with the cells' second harmonic
#: (two-harmonic maps needed for every fill), and "auto": per case the plan's choice
#: (:func:`hcdamp.dem.coupling.plan.plan`; case attrs ``planned_fidelity``, ``plan_reason``).
FIDELITIES = ("L0", "L1", "L1-2h", "L2", "auto")
CASE_SCHEMA = "sweep_case"
#: Version of the case files; 2 adds the like-for-like damping (a version-1 file is run again, not resumed).
CASE_SCHEMA_VERSION = 2
#: FRF line spacing of the cases and of their bare plates, Hz (the simulator's default).
RESOLUTION_HZ = 0.5


#: This process's solved modal plates (a dask worker keeps its own): an explicit, bounded cache object
#: (:class:`hcdamp.dem.coupling.modal.ModalCache`), shared by the cases of a sweep on one plate.
MODAL_CACHE = None


#: This process's bare-plate runs (the like-for-like reference: the same for every fill of one layout),
#: by (scene identity, level, resolution); the oldest goes first beyond :data:`BARE_CACHE_SIZE`.
BARE_RUNS = {}
BARE_CACHE_SIZE = 4


def bare_run(scene, fidelity, resolution_hz, progress=False):
    """:func:`hcdamp.validation.simulate.run_fidelity` of a bare plate, once per process (:data:`BARE_RUNS`).

    The result is shared between cases: its modes and FRFs are read, never changed.
    """
    from hcdamp.validation.simulate import run_fidelity

    key = (scene.identity(), fidelity, float(resolution_hz))
    if key not in BARE_RUNS:
        while len(BARE_RUNS) >= BARE_CACHE_SIZE:
            BARE_RUNS.pop(next(iter(BARE_RUNS)))
        BARE_RUNS[key] = run_fidelity(scene, fidelity, resolution_hz=resolution_hz, progress=progress)
    return BARE_RUNS[key]


def _plate_and_modes(scene):
    """The scene's plate and retained modes from this process's :data:`MODAL_CACHE`."""
    global MODAL_CACHE
    if MODAL_CACHE is None:
        from hcdamp.dem.coupling.modal import ModalCache

        MODAL_CACHE = ModalCache(size=4)
    return MODAL_CACHE.get(scene)


def ema_modes(frf, modes_l1, method="half-power", tol=0.05):
    """Identify the L1 FRFs like a test (:func:`hcdamp.ema.modal.identify`) and pair with the L1 modes.

    Parameters
    ----------
    frf : xarray.Dataset
        :func:`hcdamp.dem.coupling.harmonic.harmonic_balance` output.
    modes_l1 : xarray.Dataset
        :func:`hcdamp.dem.coupling.harmonic.equivalent_modes` output.
    method : {"half-power", "lscf", "circle"}
    tol : float
        Relative frequency distance within which an identified mode pairs.

    Returns
    -------
    frequency, damping : numpy.ndarray
        Hz and 1 per L1 mode; NaN where the method found no mode nearby.
    notes : list of str
        The method's warning for the paired mode, or why nothing paired.
    """
    from hcdamp.ema.modal import identify

    f = frf["frequency"].values
    band = (max(f[0], 0.5 * modes_l1["frequency"].values.min()), f[-1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the per-mode warnings are returned as notes
        found = identify(frf, method, band=band, n_bootstrap=0)
    fi, zi = found["frequency"].values, found["damping_ratio"].values
    fr, zr, notes = [], [], []
    for fn in modes_l1["frequency"].values:
        d = np.abs(fi / fn - 1.0)
        if d.size and d.min() <= tol:
            j = int(np.argmin(d))
            fr.append(fi[j]), zr.append(zi[j]), notes.append(str(found["warning"].values[j]))
        else:
            fr.append(np.nan), zr.append(np.nan), notes.append(f"{method}: no mode within {tol:.0%}")
    return np.array(fr), np.array(zr), notes


def l1_case(scene, n_side=None, bound="mean", ema_method="half-power", harmonics=1):
    """Run L1 on a scene; return the per-mode result Dataset (frequencies, damping, cost) and the FRFs.

    ``damping_ratio`` is the EMA of the FRFs with `ema_method` (None: skip it, and
    ``damping_ratio`` is then the harmonic balance's linearised value); `harmonics` 2 adds
    the cells' second harmonic (:func:`hcdamp.dem.coupling.harmonic.solve_scene`).
    """
    from hcdamp.dem.coupling import harmonic

    t0 = time.process_time()
    pm = _plate_and_modes(scene)
    t_modes = time.process_time() - t0
    kw = {} if n_side is None else {"n_side": n_side}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sol, eq = harmonic.solve_scene(scene, plate_and_modes=pm, bound=bound, harmonics=harmonics, **kw)
    for w in caught:
        warnings.warn(str(w.message), w.category, stacklevel=2)
    t_hb = time.process_time() - t0
    if ema_method is None:
        fh, zh, why = eq["frequency"].values, eq["damping_ratio"].values, ["no EMA"] * eq.sizes["mode"]
    else:
        fh, zh, why = ema_modes(sol, eq, ema_method)
    ds = xr.Dataset(
        {
            "frequency": ("mode", eq["frequency"].values, {"units": "Hz", "method": "harmonic balance, linearised"}),
            "damping_ratio": ("mode", zh, {"units": "1", "method": f"{ema_method} EMA of the L1 FRFs"}),
            "frequency_ema": ("mode", fh, {"units": "Hz"}),
            "damping_ratio_hb": ("mode", eq["damping_ratio"].values, {"units": "1"}),
            "rigid_frequency": ("mode", eq["rigid_frequency"].values, {"units": "Hz", "long_name": "L0 value"}),
            "cell_accel": ("mode", eq["cell_accel"].values, {"units": "g"}),
            "ema_note": ("mode", np.array(why, dtype=object)),
        },
        coords={"mode": np.arange(1, eq.sizes["mode"] + 1), "label": ("mode", eq["label"].values),
                "plate_mode": ("mode", eq["mode"].values)},
        attrs={
            "fidelity": "L1" if harmonics == 1 else "L1-2h",
            "particle_mass_kg": sol.attrs["particle_mass_kg"],
            "cells_per_patch": sol.attrs["cells_per_patch"],
            "points_per_patch": sol.attrs["points_per_patch"],
            "converged_all": sol.attrs["converged_all"],
            "n_warnings": len(caught),
            "warnings": " | ".join(str(w.message) for w in caught),
            "cpu_s": time.process_time() - t0,
            "cpu_modes_s": t_modes,
            "cpu_l1_s": t_hb - t_modes,
            "ema_method": str(ema_method),
            "harmonics": int(harmonics),
        },
    )
    return ds, sol


def _case_id(scene, fidelity):
    return hashlib.sha1((scene.identity() + fidelity).encode()).hexdigest()[:16]


def run_case(scene, fidelity, path):
    """Run one case and write it atomically to `path`; return the path.

    L1 runs here; L0 and L2 run through ``hcdamp simulate``'s runners (L2: virtual
    recording -> FRF -> LSCF, like a test).
    """
    planned = {}
    if fidelity == "auto":  # the plan's choice (dem.coupling.plan.choose_fidelity), recorded with its reason
        from hcdamp.dem.coupling.plan import plan

        p = plan(scene, "auto", plate_and_modes=_plate_and_modes(scene))
        level = {"L1": "L1" if p.harmonics == 1 else "L1-2h"}.get(p.fidelity, p.fidelity)
        planned = {"planned_fidelity": level, "plan_reason": p.reason}
    else:
        level = fidelity
    if level in ("L1", "L1-2h"):
        ds, data = l1_case(scene, ema_method=None, harmonics=2 if level == "L1-2h" else 1)
    else:
        ds, data = _other_fidelity(scene, level)
    ds = add_like_for_like(ds, scene, "L1" if level == "L1-2h" else level, data)
    ds.attrs.update(planned)
    ds.attrs.update(
        schema=CASE_SCHEMA, schema_version=CASE_SCHEMA_VERSION, case_id=_case_id(scene, fidelity), complete=1,
        fill_fraction=float(scene.patches[0].fill) if scene.patches else 0.0,
        patches=_json_dumps([list(p.centre) for p in scene.patches]),
    )
    write_netcdf(ds, path)
    return str(path)


def add_like_for_like(ds, scene, fidelity, data):
    """The case `ds` with the like-for-like damping of its modes (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        A case over ``mode`` (``frequency``, ``damping_ratio`` - the model's own value -
        ``label``), from :func:`l1_case` or :func:`_other_fidelity`.
    scene : dem.coupling.scene.Scene
    fidelity : {"L0", "L1", "L2"}
        The level run (L1 with the second harmonic is ``"L1"``).
    data : xarray.Dataset
        The case's FRFs (L0, L1) or recording (L2).

    Returns
    -------
    xarray.Dataset
        `ds` with ``damping_by_estimator``, ``damping_by_estimator_reason`` (mode x
        estimator), ``frequency_ema``, ``ema_note``, ``identification_spread``,
        ``identification_spread_relative``, ``zeta_peak_equivalent``, ``peak_sensor`` (mode),
        ``damping_ratio`` the half-power value, attr ``likeforlike_json``.
    """
    from hcdamp.validation.likeforlike import DEFAULT_ESTIMATOR, ESTIMATORS, like_for_like_run, protocol_json

    cpu0 = time.process_time()
    labels = [str(v) for v in ds["label"].values]
    freq, own = ds["frequency"].values, ds["damping_ratio"].values
    rows = [k for k in range(len(labels)) if np.isfinite(freq[k])]  # a mode the run did not find has no band
    modes = [{"frequency_hz": float(freq[k]), "label": labels[k],
              "damping_ratio": float(own[k]) if np.isfinite(own[k]) else None} for k in rows]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        found = like_for_like_run(scene, fidelity, modes, data, RESOLUTION_HZ, run=bare_run)
    M, E = len(labels), len(ESTIMATORS)
    zeta, why = np.full((M, E), np.nan), np.full((M, E), "the run found no mode with this label", dtype=object)
    f_ema, note = np.full(M, np.nan), np.full(M, "the run found no mode with this label", dtype=object)
    spread, rel, z_eq = np.full(M, np.nan), np.full(M, np.nan), np.full(M, np.nan)
    sensor = np.full(M, "", dtype=object)
    for k, m in zip(rows, found):
        for j, est in enumerate(ESTIMATORS):
            v = m["damping_by_estimator"][est]
            zeta[k, j] = np.nan if v is None else v
            why[k, j] = m["damping_by_estimator_reason"].get(est, "") if v is None else ""
        f = m["frequency_by_estimator"].get(DEFAULT_ESTIMATOR)
        f_ema[k] = np.nan if f is None else f
        note[k] = m["damping_by_estimator_reason"].get(DEFAULT_ESTIMATOR, "")
        spread[k] = np.nan if m["identification_spread"] is None else m["identification_spread"]
        rel[k] = np.nan if m["identification_spread_relative"] is None else m["identification_spread_relative"]
        sensor[k] = m["peak_sensor"] or ""
        z = m["zeta_peak_equivalent"].get(m["peak_sensor"]) if m["peak_sensor"] else None
        z_eq[k] = np.nan if z is None else z
    ds = ds.assign_coords(estimator=list(ESTIMATORS))
    ds["damping_by_estimator"] = (("mode", "estimator"), zeta,
                                  {"units": "1", "method": "hcdamp.ema.protocol on the case's FRFs; linearised: "
                                                           "the model's own value"})
    ds["damping_by_estimator_reason"] = (("mode", "estimator"), why)
    ds["damping_ratio"] = ("mode", zeta[:, ESTIMATORS.index(DEFAULT_ESTIMATOR)],
                           {"units": "1", "method": f"{DEFAULT_ESTIMATOR} (hcdamp.ema.protocol) of the case's FRFs"})
    ds["frequency_ema"] = ("mode", f_ema, {"units": "Hz", "method": f"{DEFAULT_ESTIMATOR} (hcdamp.ema.protocol)"})
    ds["ema_note"] = ("mode", note)
    ds["identification_spread"] = ("mode", spread, {"units": "1", "long_name": "max - min of half-power, circle, "
                                                                                "LSCF"})
    ds["identification_spread_relative"] = ("mode", rel, {"units": "1", "long_name": "spread over the median"})
    ds["zeta_peak_equivalent"] = ("mode", z_eq, {"units": "1", "long_name": "zeta_bare T_bare / T at peak_sensor"})
    ds["peak_sensor"] = ("mode", sensor)
    ds.attrs["likeforlike_json"] = _json_dumps({"modes": found, "protocol": protocol_json()})
    ds.attrs["cpu_likeforlike_s"] = time.process_time() - cpu0
    ds.attrs["cpu_s"] = float(ds.attrs.get("cpu_s", 0.0)) + ds.attrs["cpu_likeforlike_s"]
    for w in caught:
        warnings.warn(str(w.message), w.category, stacklevel=2)
    if caught:
        text = " | ".join(str(w.message) for w in caught)
        ds.attrs["warnings"] = " | ".join(t for t in (ds.attrs.get("warnings", ""), text) if t)
        ds.attrs["n_warnings"] = int(ds.attrs.get("n_warnings", 0)) + len(caught)
    return ds


def _other_fidelity(scene, fidelity):
    """L0 or L2 through :func:`hcdamp.validation.simulate.run_fidelity`, as a per-mode Dataset like :func:`l1_case`'s.

    Returns the Dataset and the run's FRFs (L0) or recording (L2).
    """
    from hcdamp.validation.simulate import run_fidelity

    t0 = time.process_time()
    found, data, info = run_fidelity(scene, fidelity, resolution_hz=RESOLUTION_HZ, progress=False)
    labels = list(scene.excited_damping)
    freq = np.full(len(labels), np.nan)
    zeta = np.full(len(labels), np.nan)
    for m in found:
        if m.get("label") in labels:
            k = labels.index(m["label"])
            freq[k], zeta[k] = m["frequency_hz"], m["damping_ratio"]
    return xr.Dataset(
        {"frequency": ("mode", freq, {"units": "Hz"}), "damping_ratio": ("mode", zeta, {"units": "1"})},
        coords={"mode": np.arange(1, len(labels) + 1), "label": ("mode", labels)},
        attrs={"fidelity": fidelity, "particle_mass_kg": info["particle_mass_kg"],
               "cpu_s": time.process_time() - t0},
    ), data


def case_complete(path, scene, fidelity):
    """True if `path` holds a complete case file of this scene and fidelity."""
    path = Path(path)
    if not path.is_file():
        return False
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            return (ds.attrs.get("complete") == 1 and ds.attrs.get("case_id") == _case_id(scene, fidelity)
                    and ds.attrs.get("schema_version") == CASE_SCHEMA_VERSION)
    except (OSError, ValueError):
        return False


def sweep_cases(scene, fills, layouts, fidelities=("L1",)):
    """The case list: (name, scene, fidelity) for fills x layouts x fidelities.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
        Base scene (its first patch is the template of every patch).
    fills : sequence of float
    layouts : sequence of sequence of (x, y)
        Patch centres of each layout (m); empty: keep the scene's patches.
    fidelities : sequence of str
    """
    for fid in fidelities:
        if fid not in FIDELITIES:
            raise InputError(f"fidelity must be one of {', '.join(FIDELITIES)}, got {fid!r}")
    cases = []
    for fill, layout, fid in itertools.product(fills, layouts, fidelities):
        sc = scene.with_patches(layout) if layout else scene
        sc = sc.with_fill(fill)
        tag = "_".join(f"{x:+.3f},{y:+.3f}" for x, y in (p.centre for p in sc.patches)) or "bare"
        cases.append((f"{fid}_F{fill:.3f}_{tag}", sc, fid))
    return cases


def run_sweep(scene, fills, layouts, out_dir, fidelities=("L1",), scheduler=None, n_workers=2, progress=True,
              estimator=None):
    """Run a parameter study on dask.distributed and combine it.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    fills : sequence of float
        Fill fractions in [0, 1].
    layouts : sequence of sequence of (x, y)
        Patch layouts (centres, m).
    out_dir : str or Path
        Folder of the case files (``<case>.nc``) and ``sweep.nc``.
    fidelities : sequence of str
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:8786``); default a
        ``LocalCluster`` of `n_workers` single-threaded processes.
    n_workers : int
    progress : bool
        Report finished cases on stderr.
    estimator : str, optional
        What ``damping_ratio`` reports (:func:`combine_cases`).

    Returns
    -------
    xarray.Dataset
        All cases over ``case`` (coords ``fill_fraction``, ``layout``, ``fidelity``),
        also written to ``out_dir/sweep.nc``; attrs ``ran``, ``skipped``.
    """
    import sys

    from dask.distributed import Client, LocalCluster, as_completed

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cases = sweep_cases(scene, fills, layouts, fidelities)
    todo = [(name, sc, fid) for name, sc, fid in cases if not case_complete(out / f"{name}.nc", sc, fid)]
    skipped = len(cases) - len(todo)
    if todo:
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=3)
            except (OSError, TimeoutError) as exc:
                raise InputError(f"cannot reach the dask scheduler at {scheduler}: {exc}") from None
        try:
            futures = [client.submit(run_case, sc, fid, str(out / f"{name}.nc"), key=f"case-{name}", pure=False)
                       for name, sc, fid in todo]
            for i, fut in enumerate(as_completed(futures), 1):
                path = fut.result()
                if progress:
                    print(f"hcdamp sweep: {i}/{len(todo)} done ({Path(path).name})", file=sys.stderr)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    combined = combine_cases([out / f"{name}.nc" for name, _, _ in cases], estimator=estimator)
    combined.attrs.update(ran=len(todo), skipped=skipped)
    write_netcdf(combined, out / "sweep.nc")
    return combined


def combine_cases(paths, estimator=None):
    """Concatenate case files over a new ``case`` dim with their parameters as coords.

    Parameters
    ----------
    paths : sequence of path
        Case files (:func:`run_case`).
    estimator : str, optional
        Of :data:`hcdamp.validation.likeforlike.ESTIMATORS`: what ``damping_ratio`` reports
        (default :data:`~hcdamp.validation.likeforlike.DEFAULT_ESTIMATOR`, the case files'
        own choice); attr ``estimator``.  The case files hold every estimator, so the choice
        needs no new run.
    """
    from hcdamp.validation.likeforlike import DEFAULT_ESTIMATOR, ESTIMATORS

    chosen = DEFAULT_ESTIMATOR if estimator is None else estimator
    if chosen not in ESTIMATORS:
        raise InputError(f"unknown estimator {chosen!r}; choose from {', '.join(ESTIMATORS)}")
    parts = []
    for p in paths:
        with xr.open_dataset(p, engine="h5netcdf") as ds:
            ds = ds.load()
        keep = [v for v in ds.data_vars if ds[v].dims in (("mode",), ("mode", "estimator")) and ds[v].dtype.kind == "f"]
        part = ds[keep].expand_dims(case=[Path(p).stem])
        part = part.assign_coords(
            likeforlike=("case", [ds.attrs.get("likeforlike_json", "")]),
            fill_fraction=("case", [ds.attrs["fill_fraction"]]),
            layout=("case", [ds.attrs["patches"]]),
            fidelity=("case", [ds.attrs["fidelity"]]),
            particle_mass_kg=("case", [float(ds.attrs["particle_mass_kg"])]),
            cpu_s=("case", [float(ds.attrs["cpu_s"])]),
        )
        if "damping_by_estimator" in part:
            part["damping_ratio"] = part["damping_by_estimator"].sel(estimator=chosen, drop=True).assign_attrs(
                units="1", method=f"{chosen} (hcdamp.ema.protocol; linearised: the model's own value)")
        parts.append(part)
    out = xr.concat(parts, dim="case", coords="different", compat="equals", join="outer")
    out.attrs["estimator"] = chosen
    return out


def table5_study(fills, mesh=None, n_side=None, two_patch=False, ci=False, ema_method="half-power", harmonics=1):
    """L1 for the paper's centre patch at each fill, beside Tables 3 and 5.

    Parameters
    ----------
    fills : sequence of float
        Fill fractions (0 gives the bare plate).
    mesh : str, optional
        Plate mesh (default: the paper scene's).
    n_side : int, optional
        Representative points per patch side.
    two_patch : bool
        Add the centre + (L/3, 0) layout at 75% and 86.1%.
    ci : bool
        Also solve with the maps' damping CI ends (3x the cost).
    ema_method : str or None
        EMA of the L1 FRFs (None: the harmonic balance's linearised damping only).
    harmonics : {1, 2}
        2: L1 with the cells' second harmonic (needs a two-harmonic map for every fill).

    Returns
    -------
    xarray.Dataset
        Over ``case`` x ``mode``: L1 ``frequency``, ``damping_ratio`` (half-power),
        ``damping_ratio_hb``, the paper's ``exp``/``comp`` damping and Table 3's bare
        values, the relative ``error_exp``; attrs ``summary_text`` and ``summary_json``.
    """
    from dataclasses import replace

    from hcdamp.dem.coupling.scene import load_scene, validate_scene

    t0 = time.perf_counter()
    base = load_scene()
    if mesh is not None:
        base = validate_scene(replace(base, mesh=mesh))
    L = base.plate_properties().length_m
    runs = [(f, ((0.0, 0.0),)) for f in fills]
    if two_patch:
        runs += [(f, ((0.0, 0.0), (L / 3, 0.0))) for f in (0.75, 0.861)]
    t5 = load_damping_table()
    t3 = load_bare_modes()
    rows = []
    for fill, layout in runs:
        sc = base.with_patches(layout).with_fill(fill)
        ds, _ = l1_case(sc, n_side=n_side, ema_method=ema_method, harmonics=harmonics)
        if ci:
            lo, _ = l1_case(sc, n_side=n_side, bound="lo", ema_method=None, harmonics=harmonics)
            hi, _ = l1_case(sc, n_side=n_side, bound="hi", ema_method=None, harmonics=harmonics)
            ds["damping_ratio_hb_ci"] = (("mode", "bound"), np.stack([lo.damping_ratio_hb.values,
                                                                      hi.damping_ratio_hb.values], axis=1))
        labels = list(ds["label"].values)
        near = np.abs(t5.fill_fraction.values - fill) < 1e-6
        exp = np.full(len(labels), np.nan)
        comp = np.full(len(labels), np.nan)
        if near.any() and len(layout) == 1:
            row = t5.isel(fill_fraction=int(np.flatnonzero(near)[0]))
            for i, lab in enumerate(labels):
                hit = np.flatnonzero(row.label.values == lab)
                if hit.size:
                    exp[i], comp[i] = float(row.exp.values[hit[0]]), float(row.comp.values[hit[0]])
        bare_f = np.array([float(t3.frequency.values[list(t3.label.values).index(lab)]) if lab in t3.label.values
                           else np.nan for lab in labels])
        ds["exp"] = ("mode", exp)
        ds["comp"] = ("mode", comp)
        ds["table3_frequency"] = ("mode", bare_f, {"units": "Hz"})
        ds["error_exp"] = ("mode", ds["damping_ratio"].values / exp - 1.0)
        ds["error_exp_hb"] = ("mode", ds["damping_ratio_hb"].values / exp - 1.0)
        ds = ds.drop_vars("ema_note").expand_dims(case=[len(rows)])
        ds = ds.assign_coords(fill_fraction=("case", [fill]), layout=("case", [_json_dumps(layout)]),
                              particle_mass_kg=("case", [ds.attrs["particle_mass_kg"]]))
        rows.append(ds)
    out = xr.concat(rows, dim="case", combine_attrs="drop_conflicts")
    out.attrs["wall_s"] = time.perf_counter() - t0
    out.attrs["summary_text"], out.attrs["summary_json"] = _summaries(out)
    return out


def _summaries(ds):
    lines = ["fill  layout  mass_kg | mode   f_T3   f_L1   f_L0 | zeta_exp zeta_comp zeta_L1(ema) zeta_L1(hb) "
             "err(ema) err(hb) | cell_g"]
    doc = {"cases": [], "wall_s": ds.attrs["wall_s"]}
    for c in range(ds.sizes["case"]):
        r = ds.isel(case=c)
        n_patch = len(json.loads(str(r.layout.values)))
        case = {"fill_fraction": float(r.fill_fraction), "patches": n_patch,
                "particle_mass_kg": float(r.particle_mass_kg), "modes": []}
        for m in range(r.sizes["mode"]):
            v = {k: float(r[k].values[m]) for k in ("table3_frequency", "frequency", "rigid_frequency", "exp",
                                                   "comp", "damping_ratio", "damping_ratio_hb", "error_exp",
                                                   "error_exp_hb", "cell_accel")}
            v["label"] = str(r.label.values[m])
            if "damping_ratio_hb_ci" in r:
                v["damping_ratio_hb_ci"] = [float(x) for x in r["damping_ratio_hb_ci"].values[m]]
            case["modes"].append(v)
            lines.append(
                f"{float(r.fill_fraction):5.3f} {n_patch:>4}p {float(r.particle_mass_kg):7.3f} | {v['label']:5} "
                f"{v['table3_frequency']:6.1f} {v['frequency']:6.1f} {v['rigid_frequency']:6.1f} | "
                f"{v['exp']:8.4f} {v['comp']:9.4f} {v['damping_ratio']:12.4f} {v['damping_ratio_hb']:11.4f} "
                f"{v['error_exp']:+8.1%} {v['error_exp_hb']:+7.1%} | {v['cell_accel']:5.2f}")
        doc["cases"].append(case)
    centre = [c for c in doc["cases"] if c["patches"] == 1 and any(math.isclose(c["fill_fraction"], f)
                                                                   for f in (0.5, 0.75, 0.861))]
    for key, name in (("error_exp", "EMA of the L1 FRFs"), ("error_exp_hb", "harmonic balance, linearised")):
        errs = [abs(m[key]) for c in centre for m in c["modes"] if math.isfinite(m[key])]
        total = sum(len(c["modes"]) for c in centre)
        if errs:
            doc[f"mean_abs_{key}"] = float(np.mean(errs))
            doc[f"max_abs_{key}"] = float(np.max(errs))
            doc[f"n_{key}"] = len(errs)
            lines.append(f"mean |error| vs experiment at 50/75/86.1% ({name}): {np.mean(errs):.1%} "
                         f"(max {np.max(errs):.1%}; {len(errs)} of {total} modes identified)")
    lines.append(f"wall time {ds.attrs['wall_s']:.1f} s")
    return "\n".join(lines), _json_dumps(doc)
