"""Test-to-report wiring: recording -> FRF -> modal identification (every method) ->
expansion onto the built-in plate -> correlation against the model -> report inputs.

Each stage is a function of xarray data and a :class:`Settings` (one frozen record of
every processing choice, printed in the report), timed in CPU seconds so the report
can chart speed against accuracy.  Stages that cost time write their result to a
cache folder keyed by a hash of everything that decides it (:func:`cache_key`), so a
second run with the same inputs and settings reuses them.
"""

import dataclasses
import hashlib
import json
import time
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from hcdamp.data import load_damping_table, load_plate
from hcdamp.data.atomic import write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.validation.errors import one_line
from hcdamp.ema.frf import estimate_frf
from hcdamp.ema.modal import METHODS, identify, stabilization_diagram as modal_stabilization_diagram
from hcdamp.ema.netcdf import read_frf, write_frf
from hcdamp.expansion.correlate import correlate
from hcdamp.expansion.expand import expand
from hcdamp.expansion.measured import align_measured
from hcdamp.expansion.sensors import map_sensors
from hcdamp.validation.report import ReportInputs
from hcdamp.validation.report.tables import primary_method

#: Table 5's centre patch (m): a scene with exactly this patch is "the paper's".
PAPER_PATCH = dict(centre=(0.0, 0.0), size=(0.25, 0.25), material="acrylic")


@dataclasses.dataclass(frozen=True)
class Settings:
    """Every processing choice of a run (units in the names)."""

    resolution_hz: float = 0.5
    window: str = "hann"
    overlap: float = 2 / 3
    estimator: str = "H1"
    band_hz: tuple = (100.0, 990.0)
    frf_band_hz: tuple | None = None
    methods: tuple = METHODS
    max_order: int = 60
    n_bootstrap: int = 40
    expansion: str = "auto"

    def __post_init__(self):
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or not self.methods:
            raise InputError(f"unknown identification method(s) {unknown}; choose from {', '.join(METHODS)}")
        lo, hi = self.band_hz
        if not (0 < lo < hi):
            raise InputError(f"band must be 0 < FMIN < FMAX Hz, got {lo} {hi}")

    def as_dict(self):
        return {k: (list(v) if isinstance(v, tuple) else round(v, 6) if isinstance(v, float) else v)
                for k, v in dataclasses.asdict(self).items()}

    def commands(self, recording="recording.nc", frf="frf.nc"):
        """The ``hcdamp`` commands that reproduce the test side of a run."""
        lo, hi = self.band_hz
        band = "" if self.frf_band_hz is None else f" --band {self.frf_band_hz[0]:g} {self.frf_band_hz[1]:g}"
        out = [f"hcdamp frf {recording} -o {frf} --resolution {self.resolution_hz:g} --window {self.window} "
               f"--overlap {self.overlap:.4g} --estimator {self.estimator}{band}"]
        out += [f"hcdamp modal {frf} --method {m} --band {lo:g} {hi:g} -o modes_{m}.nc" for m in self.methods]
        return out


def cache_key(*parts):
    """A short hash of JSON-serialisable parts (settings, scene identity, code version)."""
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _cached(path, compute, read, write):
    """Return ``read(path)`` if it exists, else compute, write and return it (with a flag)."""
    if path is not None and Path(path).is_file():
        return read(path), True
    value = compute()
    if path is not None:
        write(value, path)
    return value, False


def _read_modes(path):
    """Modes from a NetCDF/UFF 55/CSV file, validated by the modes contract (:func:`hcdamp.ema.modes.read`)."""
    from hcdamp.ema.modes import read

    return read(path)


def stabilization_diagram(frf, band_hz, max_order):
    """LSCF stabilization diagram of an FRF dataset over a band (the poles :func:`hcdamp.ema.modal.identify` selects from).

    Returns
    -------
    xarray.Dataset
        :func:`hcdamp.ema.modal.stabilization_diagram` output.
    """
    return modal_stabilization_diagram(frf, band_hz, max_order)


@dataclasses.dataclass
class MeasuredSide:
    """The processed test: FRFs, modes per method, stabilization diagram, CPU seconds per stage."""

    frf: xr.Dataset
    modes: dict
    stabilization: xr.Dataset
    cpu_s: dict
    reused: list


def process_test(data, settings, cache=None, progress=None, given=None):
    """FRF estimation and modal identification by every method of `settings`.

    Parameters
    ----------
    data : xarray.Dataset
        A recording (recording schema; only read when the FRF is not cached) or an FRF
        dataset (frf schema: used as it is).
    settings : Settings
    cache : pathlib.Path, optional
        Folder for ``frf.nc`` and ``modes_<method>.nc`` (keyed by the caller).
    progress : callable, optional
        Called with a short label before each stage.
    given : dict, optional
        ``{method: modes}`` already identified (used instead of identifying; ``cpu_s``
        from their attrs).

    Returns
    -------
    MeasuredSide
    """
    step = progress or (lambda label: None)
    cpu, reused = {}, []
    path = (lambda name: None if cache is None else Path(cache) / name)
    t = time.process_time()
    if "frf" in data:
        frf = data
    else:
        step(f"FRF (Welch, {settings.estimator})")
        frf, hit = _cached(path("frf.nc"), lambda: estimate_frf(
            data, resolution=settings.resolution_hz, window=settings.window, overlap=settings.overlap,
            estimator=settings.estimator, band=settings.frf_band_hz), read_frf, write_frf)
        if hit:
            reused.append("frf.nc")
    cpu["frf"] = time.process_time() - t
    modes = dict(given or {})
    for m in modes:
        cpu[m] = float(modes[m].attrs.get("cpu_s", np.nan))
    for m in settings.methods:
        if m in modes:
            continue
        step(f"modal identification: {m}")
        t = time.process_time()
        modes[m], hit = _cached(path(f"modes_{m}.nc"), lambda: identify(
            frf, m, settings.band_hz, max_order=settings.max_order, n_bootstrap=settings.n_bootstrap),
            _read_modes, lambda value, p: None)
        if hit:
            reused.append(f"modes_{m}.nc")
            cpu[m] = float(modes[m].attrs.get("cpu_s", np.nan))
        else:
            cpu[m] = time.process_time() - t
            modes[m].attrs["cpu_s"] = cpu[m]
            if cache is not None:
                write_netcdf(modes[m], path(f"modes_{m}.nc"))
    step("stabilization diagram")
    stab = stabilization_diagram(frf, settings.band_hz, settings.max_order)
    return MeasuredSide(frf=frf, modes=modes, stabilization=stab.drop_vars("shape"), cpu_s=cpu, reused=reused)


@dataclasses.dataclass
class ModelSide:
    """The model a test is correlated against.

    Attributes
    ----------
    fe : data.femodel.FEModel
        The model's M, K (expansion target) and DOF table.
    modes : xarray.Dataset
        ``frequency``, ``damping_ratio``, ``shape(mode, dof)`` over ``fe``'s DOFs, coord ``label``.
    frf : xarray.Dataset or None
        Model transmissibilities at the sensors (frf schema), attrs ``label``.
    label : str
        What the model is, e.g. "L0: bare plate + rigidly attached particle mass".
    cpu_s : float
    outline : tuple
        (xmin, xmax, ymin, ymax) of the clamped border, m.
    """

    fe: object
    modes: xr.Dataset
    frf: xr.Dataset | None
    label: str
    cpu_s: float
    outline: tuple


def model_from_scene(scene, fidelity="L0"):
    """The scene's model at a fidelity level: FE model, modes with shapes, FRFs at the sensors.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    fidelity : {"L0", "L1", "auto"}
        auto: the plan's choice (:func:`hcdamp.dem.coupling.plan.plan`; its reason in the FRF's attr
        ``plan_reason``, shown by the report), refused where it needs L2;
        L0: bare plate + rigidly attached particle mass (:func:`hcdamp.dem.coupling.lumped.simulate_l0`);
        L1: harmonic balance with the describing-function maps
        (:func:`hcdamp.dem.coupling.harmonic.solve_scene`); its excited modes' frequency and
        damping replace the bare plate's, shapes stay the bare plate's.

    Returns
    -------
    ModelSide

    Raises
    ------
    InputError
        Unknown fidelity, or L1 without a describing-function map for the scene's fill.
    """
    from hcdamp.dem.coupling.harmonic import solve_scene
    from hcdamp.dem.coupling.lumped import simulate_l0
    from hcdamp.dem.coupling.modal import modal_plate
    from hcdamp.dem.plate import build_plate

    t = time.process_time()
    props = scene.plate_properties()
    outline = (-props.length_m / 2, props.length_m / 2, -props.width_m / 2, props.width_m / 2)
    reason, harmonics, pm = "", 1, None
    if fidelity == "auto":  # the plan's choice, limited to the levels with model modes (L0, L1)
        from hcdamp.dem.coupling.plan import plan

        p = plan(scene, "auto")
        if p.fidelity not in ("L0", "L1"):
            raise InputError(f"the report's model is L0 or L1; for this scene fidelity auto needs {p.fidelity}: {p.reason}")
        fidelity, reason, harmonics, pm = p.fidelity, p.reason, p.harmonics, p.plate_and_modes
    if fidelity == "L0":
        modes, frf = simulate_l0(scene, resolution_hz=0.5)
        plate = build_plate(props, mesh=scene.mesh)
        label = "L0: bare plate + rigidly attached particle mass"
    elif fidelity == "L1":
        plate, modes = modal_plate(scene) if pm is None else pm
        frf, l1 = solve_scene(scene, plate_and_modes=(plate, modes), harmonics=harmonics)
        f, z = modes["frequency"].values.copy(), modes["damping_ratio"].values.copy()
        pos = {int(m): k for k, m in enumerate(modes["mode"].values)}
        for m, fl, zl in zip(l1["mode"].values, l1["frequency"].values, l1["damping_ratio"].values):
            f[pos[int(m)]], z[pos[int(m)]] = fl, zl
        modes = modes.assign(frequency=("mode", f, {"units": "Hz"}), damping_ratio=("mode", z, {"units": "1"}))
        frf = frf[["frf", "coherence"]].assign_attrs(frf.attrs)
        label = "L1: harmonic balance with describing-function cells"
    else:
        raise InputError(f"unknown fidelity {fidelity!r} for the report model; use L0 or L1")
    frf.attrs["label"] = fidelity
    if reason:
        frf.attrs["plan_reason"] = f"{fidelity} ({reason})"
    return ModelSide(fe=plate.fe, modes=modes, frf=frf, label=label, cpu_s=time.process_time() - t, outline=outline)


def expand_and_correlate(test, model, sensors, settings):
    """Expand the primary method's shapes onto the model and correlate them with the model modes.

    Returns
    -------
    expanded : xarray.Dataset
        :func:`hcdamp.expansion.expand.expand` output.
    correlation : xarray.Dataset
        ``mac(mode, model_mode)`` at the sensors and ``pair(mode)`` for the report, plus
        the rest of :func:`hcdamp.expansion.correlate.correlate`'s output.
    cpu_s : float
    """
    t = time.process_time()
    primary = primary_method(test.modes)
    measured = test.modes[primary]
    smap = map_sensors(model.fe.dofs, sensors, outline=model.outline)
    expanded = expand(model.fe, smap, measured, method=settings.expansion)
    f, phi_m, rows, _ = align_measured(measured, smap.channels)
    C = smap.C[rows]
    fe_shape = model.modes["shape"].values
    corr = correlate(f, phi_m, model.modes["frequency"].values, np.asarray(C @ fe_shape.T).T,
                     [smap.channels[r] for r in rows], expanded=expanded["shape"].values, fe_shape_full=fe_shape,
                     M=model.fe.M)
    corr = corr.rename({"test": "mode", "fe": "model_mode"})
    return expanded, corr, time.process_time() - t


def is_paper_scene(scene):
    """True when the scene is Table 5's: one acrylic 250 x 250 mm patch at the plate centre."""
    if len(scene.patches) != 1:
        return False
    p = scene.patches[0]
    return (np.allclose(p.centre, PAPER_PATCH["centre"]) and np.allclose(p.size, PAPER_PATCH["size"])
            and p.material == PAPER_PATCH["material"])


def damping_by_fill(table, fill, label):
    """This run's damping ratios in Table 5's mode numbering (by shape label), over one fill fraction."""
    t5 = load_damping_table()
    z = np.full(t5.sizes["mode"], np.nan)
    labels = list(table["model_label"].values)
    primary = table.attrs["primary_method"]
    for k, lab in enumerate(t5["label"].values):
        if lab in labels:
            z[k] = float(table["damping_ratio"].sel({"method": primary}).values[labels.index(lab)])
    return xr.DataArray(z[None, :], dims=("fill_fraction", "mode"),
                        coords={"fill_fraction": [float(fill)], "mode": t5["mode"].values}, attrs={"label": label})


def damping_error(modes, truth, match=0.03):
    """Mean relative damping error over the reference modes, a missing mode counting as 1 (100%).

    Parameters
    ----------
    modes, truth : xarray.Dataset
        ``frequency(mode)`` (Hz) and ``damping_ratio(mode)``: identified and reference.
    match : float
        A mode is the reference mode when the frequencies agree within this fraction.

    Returns
    -------
    error : float
    found : int
        Reference modes found.
    """
    f, z = modes["frequency"].values, modes["damping_ratio"].values
    errs = []
    for fr, zr in zip(truth["frequency"].values, truth["damping_ratio"].values):
        k = int(np.argmin(np.abs(f - fr))) if f.size else -1
        ok = k >= 0 and abs(f[k] - fr) <= match * fr and np.isfinite(z[k])
        errs.append(abs(z[k] / zr - 1) if ok else 1.0)
    return float(np.mean(errs)) if errs else np.nan, int(sum(e < 1.0 for e in errs))


def speed_accuracy(test, reference=None, band_hz=None, extra=None):
    """CPU time and mean relative damping error (:func:`damping_error`) per identification method.

    Parameters
    ----------
    test : MeasuredSide
    reference : xarray.Dataset, optional
        ``frequency(mode)``, ``damping_ratio(mode)`` of the truth (a virtual test's own model).
    band_hz : (float, float), optional
        Only reference modes in this band count.
    extra : dict, optional
        ``{name: cpu_s}`` of stages without a reference (drawn as such).

    Returns
    -------
    xarray.Dataset
        Over ``method``: ``cpu_s`` (s), ``damping_error`` (1, NaN without reference),
        ``found`` (reference modes found, -1 without reference).
    """
    if reference is not None and band_hz is not None:
        f = reference["frequency"].values
        reference = reference.isel(mode=np.flatnonzero((f >= band_hz[0]) & (f <= band_hz[1])))
    names, cpu, err, found = [], [], [], []
    for m, ds in test.modes.items():
        e, n = damping_error(ds, reference) if reference is not None else (np.nan, -1)
        names.append(m)
        cpu.append(test.cpu_s[m])
        err.append(e)
        found.append(n)
    for name, c in (extra or {}).items():
        names.append(name)
        cpu.append(c)
        err.append(np.nan)
        found.append(-1)
    return xr.Dataset({"cpu_s": ("method", cpu, {"units": "s"}), "damping_error": ("method", err, {"units": "1"}),
                       "found": ("method", found)}, coords={"method": names})


def report_inputs(test, model, sensors, settings, *, expanded=None, correlation=None, timings=None,
                  fill_curve=None, commands=(), warnings_=(), title=None, extra_settings=None, calibration=None):
    """Assemble :class:`hcdamp.validation.report.ReportInputs` from the stages' outputs."""
    props = load_plate()
    run_warnings = list(warnings_)
    for m, ds in test.modes.items():
        if ds.sizes["mode"] == 0:
            run_warnings.append(f"{m}: no modes identified in {settings.band_hz[0]:g}-{settings.band_hz[1]:g} Hz")
    model_modes = model.modes[["frequency", "damping_ratio"]]
    all_settings = {"model": model.label, **{k: v for k, v in settings.as_dict().items()},
                    **(extra_settings or {})}
    all_settings["cpu_s"] = ", ".join(f"{k} {v:.2f}" for k, v in test.cpu_s.items())
    if test.reused:
        all_settings["reused from cache"] = ", ".join(test.reused)
    return ReportInputs(
        test_frf=test.frf, modes=test.modes, model_frf=model.frf, model_modes=model_modes,
        stabilization=test.stabilization, expanded=expanded, correlation=correlation,
        damping_by_fill=fill_curve, timings=timings, sensors=sensors,
        plate_size=(props.length_m, props.width_m), settings=all_settings, commands=list(commands),
        warnings=run_warnings, title=title or "hcdamp test-vs-model correlation report", calibration=calibration,
    )


def like_for_like(test, model, scene, fidelity, table, n_bootstrap=40):
    """Test and model damping through the one identification protocol, and the peak-equivalent comparison.

    The modes are the scene's excited modes the model has; the model's expected frequencies
    are its resonances, the test's those of its primary-method mode paired with them in the
    mode table (the model's where none).  The bare plate is the scene without patches at
    the same fidelity.  See :func:`hcdamp.validation.likeforlike.compare`.

    Returns
    -------
    xarray.Dataset or None
        None when the model has no FRFs (a FE model folder).
    """
    from hcdamp.validation.likeforlike import compare

    if model.frf is None or scene is None:
        return None
    mm = model.modes
    mlabels = [str(s) for s in mm["label"].values]
    labels = [lab for lab in scene.excited_damping if lab in mlabels]
    if not labels:
        return None
    pos = [mlabels.index(lab) for lab in labels]
    bare = model_from_scene(dataclasses.replace(scene, patches=()), fidelity)
    blabels = [str(s) for s in bare.modes["label"].values]
    bpos = [blabels.index(lab) for lab in labels]
    primary = table.attrs["primary_method"]
    test_f = table["frequency"].sel(method=primary).values
    rows = {str(lab): k for k, lab in enumerate(table["model_label"].values)}
    model_hz = mm["frequency"].values[pos]
    test_hz = [test_f[rows[lab]] if lab in rows and np.isfinite(test_f[rows[lab]]) else f
               for lab, f in zip(labels, model_hz)]
    return compare(test.frf, model.frf, bare.frf, labels, model_hz, test_hz, bare.modes["frequency"].values[bpos],
                   bare.modes["damping_ratio"].values[bpos], mm["damping_ratio"].values[pos], n_bootstrap)


def quiet(func, *args, **kwargs):
    """Call `func` and return ``(result, [warning messages])`` instead of printing warnings."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = func(*args, **kwargs)
    return out, [str(w.message) for w in caught]


def model_from_spec(spec, fidelity="L0", fmax_hz=2000.0):
    """The model named on the command line: "builtin"/"paper", a scene TOML, or a FE model folder.

    Parameters
    ----------
    spec : str
        ``"builtin"`` or ``"paper"`` (the embedded paper scene), a ``.toml`` scene file, or a
        folder with ``M.mtx``, ``K.mtx``, ``dofs.csv``.
    fidelity : {"L0", "L1"}
        For scenes.
    fmax_hz : float
        For a FE folder: model modes up to this frequency, Hz.

    Returns
    -------
    model : ModelSide
    scene : dem.coupling.scene.Scene or None
    """
    from hcdamp.dem.coupling.scene import load_scene
    from hcdamp.dem.plate import read_matrix_market
    from hcdamp.expansion.femodes import fe_modes

    path = Path(spec)
    if spec in ("builtin", "paper") or path.suffix.lower() == ".toml":
        scene = load_scene(None if spec in ("builtin", "paper") else path)
        return model_from_scene(scene, fidelity), scene
    if path.is_dir():
        t = time.process_time()
        fe = read_matrix_market(path)
        modes = fe_modes(fe, fmax_hz=fmax_hz)
        modes["damping_ratio"] = ("mode", np.full(modes.sizes["mode"], np.nan), {"units": "1"})
        return ModelSide(fe=fe, modes=modes, frf=None, label=f"FE model {path} (undamped)",
                         cpu_s=time.process_time() - t, outline=None), None
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    raise InputError(f"{spec}: the model must be 'builtin', a scene .toml or a folder with M.mtx, K.mtx, dofs.csv")


def load_test(path):
    """Open a test file: FRFs (.nc/.h5 with ``frf``, .uff/.unv with 58 types 4/5) or any recording
    :func:`hcdamp.ema.io.read_recording` reads.

    Returns
    -------
    kind : {"frf", "recording"}
    data : xarray.Dataset
    """
    from hcdamp.ema.io import read_recording

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    if path.suffix.lower() in (".nc", ".nc4", ".h5", ".hdf5"):
        try:
            with xr.open_dataset(path, engine="h5netcdf") as ds:
                is_frf = "frf" in ds
        except (OSError, ValueError) as exc:
            raise InputError(f"{path}: not a readable NetCDF/HDF5 file ({one_line(exc)})") from None
        if is_frf:
            return "frf", read_frf(path)
    if path.suffix.lower() in (".uff", ".unv"):  # time histories (58 type 1) or FRFs (types 4/5)
        from hcdamp.ema.uff import FUNC_FRF, FUNC_TRANSMISSIBILITY, read_frf_uff, read_uff_headers

        if any(h["type"] == 58 and int(h["func_type"]) in (FUNC_FRF, FUNC_TRANSMISSIBILITY)
               for h in read_uff_headers(path)):
            return "frf", read_frf_uff(path)
    return "recording", read_recording(path)


def report_from_files(test_path, model_spec, out, settings=None, fidelity="L0", modes_paths=(), sensors=None,
                      command="", progress=None, calibration=None):
    """``hcdamp report``: process a test file, correlate it with a model, write the report.

    Parameters
    ----------
    test_path : str or os.PathLike
        Recording (.uff/.unv/.nc/.h5/.csv) or FRF dataset (.nc/.h5).
    model_spec : str
        See :func:`model_from_spec`.
    out : str or os.PathLike
        Report folder.
    settings : Settings, optional
    fidelity : str
        Scene model fidelity.
    modes_paths : sequence of path
        Identified modes files (modes schema) to use instead of identifying them; their
        attrs ``method`` names the method.
    sensors : xarray.Dataset, optional
        Sensor layout (default: the scene's, else :func:`hcdamp.data.load_sensors`).
    command : str
        The command line, printed in the report.
    progress : callable, optional
    calibration : dict, optional
        A validated CAL.json (:func:`hcdamp.validation.calibration.calfile.read_calibration`):
        the report adds the calibrated damping of the model scene beside the test's.

    Returns
    -------
    dict
        :func:`hcdamp.validation.report.write_report` output.
    """
    from hcdamp.data import load_sensors
    from hcdamp.validation.report import write_report
    from hcdamp.validation.report.tables import mode_table

    settings = settings or Settings()
    step = progress or (lambda label: None)
    if model_spec not in ("builtin", "paper") and not Path(model_spec).exists():
        raise FileNotFoundError(2, "No such file or directory", str(model_spec))
    given = {}
    for p in modes_paths:
        if not Path(p).is_file():
            raise FileNotFoundError(2, "No such file or directory", str(p))
        ds = _read_modes(p)
        if ds.attrs.get("schema") != "modes" or "frequency" not in ds:
            raise InputError(f"{p}: not a modes file (schema 'modes')")
        given[str(ds.attrs.get("method", Path(p).stem))] = ds
    kind, data = load_test(test_path)
    step("model")
    model, notes = quiet(model_from_spec, model_spec, fidelity, 2 * settings.band_hz[1])
    model, scene = model
    if sensors is None:
        sensors = scene.sensor_table() if scene is not None else load_sensors()
    try:
        test = process_test(data, settings, progress=step, given=given)
    finally:
        data.close()
    step("expansion and correlation")
    (expanded, corr, cpu_exp), caught = quiet(expand_and_correlate, test, model, sensors, settings)
    notes += caught
    table = mode_table(test.modes, model.modes, corr, expanded)
    fill_curve = None
    if scene is not None and is_paper_scene(scene):
        fill_curve = damping_by_fill(table, scene.patches[0].fill, f"this test vs {fidelity} model scene")
    lfl, caught = quiet(like_for_like, test, model, scene, fidelity, table, settings.n_bootstrap)
    notes += caught
    cal_table = None
    if calibration is not None:
        if scene is None:
            raise InputError("--calibration needs a scene model (the calibrated L1 forward model runs on it)")
        from hcdamp.validation.calibration.run import predict
        from hcdamp.validation.report.tables import calibration_table

        predicted, caught = quiet(predict, calibration, scene)
        notes += caught
        cal_table = calibration_table(table, predicted, calibration)
    timings = speed_accuracy(test, extra={f"expansion ({settings.expansion})": cpu_exp, "model": model.cpu_s})
    commands = ([command] if command else []) + (settings.commands(str(test_path)) if kind == "recording"
                                                 else settings.commands(frf=str(test_path))[1:])
    inputs = report_inputs(test, model, sensors, settings, expanded=expanded, correlation=corr, timings=timings,
                           fill_curve=fill_curve, commands=commands, warnings_=notes, calibration=cal_table,
                           extra_settings={"test": str(test_path), "model spec": model_spec,
                                           "modes given": ", ".join(map(str, modes_paths)) or "none"})
    inputs.likeforlike = lfl
    step("report")
    return write_report(inputs, out)
