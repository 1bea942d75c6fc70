"""The end-to-end demo: the paper's test, simulated, measured, identified, correlated, reported.

On the embedded default scene (``data/scenes/paper_centre.toml``: Table 1 plate, one
acrylic 250 x 250 mm patch at the centre, 75% fill, 0.5 g linear sweep 10-1000 Hz):

1. the virtual test's modal model: L1 (harmonic balance with the describing-function
   maps) when the map for the scene's fill exists, else L0 (rigidly attached particle
   mass) - the report and the console say which;
2. its exact sine-sweep response at the 13 sensors and the base (:func:`hcdamp.ema.synth.simulate_sweep`)
   with measurement noise, written as UFF 58b and NetCDF;
3. the NetCDF read back and processed like a real test (:mod:`hcdamp.validation.pipeline`):
   FRF, modal identification by every method, expansion (auto) onto the built-in plate,
   correlation against the L0 model;
4. the report (HTML + PDF).

Everything up to the identified modes is cached under ``OUT/cache/<key>/``, the key a
hash of the scene, the settings and the noise, so a second run only redoes the model,
the expansion and the report.
"""

import shlex
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr
from tqdm import tqdm

from hcdamp.data import load_damping_table, to_sensors_csv
from hcdamp.data.atomic import atomic_path, write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.modal import sensor_rows
from hcdamp.dem.coupling.scene import load_scene
from hcdamp.dem.plate import build_plate
from hcdamp.ema.netcdf import open_recording, write_recording
from hcdamp.ema.synth import simulate_sweep
from hcdamp.ema.uff import write_recording_uff
from hcdamp.validation import pipeline
from hcdamp.validation.report import write_report
from hcdamp.validation.report.tables import mode_table
from hcdamp.validation.studies.reproduce import table5

#: Measurement noise: white, this fraction of each channel's RMS (a 2% noise floor).
NOISE = 0.02
#: Modes whose largest modal constant is below this fraction of the largest overall are not swept.
NEGLIGIBLE = 1e-6


def _version():
    try:
        return metadata.version("hcdamp")
    except metadata.PackageNotFoundError:
        return "unknown"


def maps_identity(scene):
    """Name and size of the describing-function map each patch would use (None if none): part of the cache key."""
    from hcdamp.dem.coupling.surrogate import map_filename, shipped_map_path, user_cache_dir

    out = []
    for p in scene.patches:
        name = map_filename(p.particles_per_cell, p.material, scene.contact)
        user = user_cache_dir() / name
        shipped = shipped_map_path(p.particles_per_cell, p.material, scene.contact)
        found = user if user.is_file() else shipped
        out.append(None if found is None else (name, len(found.read_bytes())))
    return out


def virtual_test_model(scene):
    """The modal model of the virtual test at the scene's sensors, at the best available fidelity.

    Returns
    -------
    truth : xarray.Dataset
        ``frequency``, ``damping_ratio``, ``modal_constant(mode, channel)`` (φΓ) and the
        sensor coords: the input of :func:`hcdamp.ema.synth.simulate_sweep` and the reference of
        the speed-vs-accuracy chart.
    fidelity : str
        "L1" or "L0".
    notes : list of str
        Why L0 was used, and the model's own warnings.
    cpu_s : float
        CPU seconds of the model.
    """
    notes = []
    try:
        model, caught = pipeline.quiet(pipeline.model_from_scene, scene, "L1")
        notes += caught
    except InputError as exc:
        notes.append(f"L1 unavailable ({exc}); the virtual test is L0 (rigidly attached particle mass: no particle damping)")
        model, caught = pipeline.quiet(pipeline.model_from_scene, scene, "L0")
        notes += caught
    fidelity = str(model.frf.attrs["label"])
    sensors = scene.sensor_table()
    plate = build_plate(scene.plate_properties(), mesh=scene.mesh)
    rows = sensor_rows(plate, model.modes, sensors)  # (sensor, mode)
    A = (rows * model.modes["participation"].values[None, :]).T  # (mode, sensor)
    keep = np.abs(A).max(axis=1) > NEGLIGIBLE * np.abs(A).max()
    m = model.modes.isel(mode=np.flatnonzero(keep))
    truth = xr.Dataset(
        {"frequency": ("mode", m["frequency"].values, {"units": "Hz"}),
         "damping_ratio": ("mode", m["damping_ratio"].values, {"units": "1"}),
         "modal_constant": (("mode", "channel"), A[keep], {"units": "1"})},
        coords={"mode": np.arange(1, int(keep.sum()) + 1), "label": ("mode", m["label"].values),
                "channel": sensors["channel"].values, "x": ("channel", sensors["x"].values),
                "y": ("channel", sensors["y"].values), "direction": ("channel", sensors["direction"].values)},
        attrs={"fidelity": fidelity, "source": model.label},
    )
    return truth, fidelity, notes, model.cpu_s


def run_demo(out="hcdamp-out", scene=None, settings=None, duration_s=None, noise=NOISE, seed=0, progress=True):
    """Run the demo and write its report.

    Parameters
    ----------
    out : str or os.PathLike
        Output folder (created).
    scene : dem.coupling.scene.Scene, optional
        Default: the embedded paper scene.
    settings : validation.pipeline.Settings, optional
    duration_s : float, optional
        Override the scene's sweep duration, s (a faster sweep is a shorter run).
    noise : float
        Measurement noise, fraction of each channel's RMS.
    seed : int
        Noise seed.
    progress : bool
        tqdm progress on stderr.

    Returns
    -------
    dict
        ``report`` (html path), ``pdf``, ``recording_nc``, ``recording_uff``, ``fidelity``,
        ``cache`` (folder), ``reused`` (cached files used), ``wall_s``, ``table`` (mode table).
    """
    wall = time.time()
    out = Path(out)
    scene = load_scene() if scene is None else scene
    if duration_s is not None:
        scene = scene.with_excitation(duration_s=float(duration_s))
    exc = scene.excitation
    settings = settings or pipeline.Settings(frf_band_hz=(min(exc.f0_hz, exc.f1_hz), exc.top_frequency_hz))
    if exc.kind != "linear-sweep":
        raise InputError(f"the demo sweeps the plate; the scene's excitation is {exc.kind!r}")
    key = pipeline.cache_key(scene.identity(), maps_identity(scene), settings.as_dict(), noise, seed, _version())
    cache = out / "cache" / key
    cache.mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=10 + len(settings.methods), desc="demo", file=sys.stderr, disable=not progress,
               bar_format="{desc}: {n_fmt}/{total_fmt} [{elapsed}] {postfix}")

    def step(label):
        bar.set_postfix_str(label)
        bar.update(1)

    try:
        step("virtual test model")
        rec_nc, rec_uff, truth_nc = cache / "recording.nc", cache / "recording.uff", cache / "truth.nc"
        reused = []
        if truth_nc.is_file():
            truth = xr.load_dataset(truth_nc, engine="h5netcdf")
            fidelity, notes = truth.attrs["fidelity"], [n for n in truth.attrs["notes"].split("\n") if n]
            reused.append("truth.nc")
        else:
            truth, fidelity, notes, _ = virtual_test_model(scene)
            write_netcdf(truth.assign_attrs(notes="\n".join(notes)), truth_nc)
        step(f"simulating the {fidelity} sweep test")
        if rec_nc.is_file() and rec_uff.is_file():
            reused += ["recording.nc", "recording.uff"]
        else:
            rec = simulate_sweep(truth, fs=scene.fs, duration=exc.duration_s, f0=exc.f0_hz, f1=exc.f1_hz,
                                 amplitude=exc.amplitude_g, noise=noise, seed=seed)
            rec.attrs["excitation"] += f"; virtual test {fidelity}, noise {noise:.1%} RMS"
            step("writing UFF 58b and NetCDF")
            write_recording_uff(rec, rec_uff)
            write_recording(rec, rec_nc)
        rec = open_recording(rec_nc)
        try:
            test = pipeline.process_test(rec, settings, cache=cache, progress=step)
        finally:
            rec.close()
        reused += test.reused
        step("model (L0) for the correlation")
        model, caught = pipeline.quiet(pipeline.model_from_scene, scene, "L0")
        notes += caught
        step("expansion (auto) and correlation")
        sensors = scene.sensor_table()
        (expanded, corr, cpu_exp), caught = pipeline.quiet(pipeline.expand_and_correlate, test, model, sensors, settings)
        notes += caught
        timings = pipeline.speed_accuracy(test, reference=truth, band_hz=settings.band_hz,
                                          extra={f"expansion ({settings.expansion})": cpu_exp, "model L0": model.cpu_s})
        table = mode_table(test.modes, model.modes, corr, expanded)
        fill_curve = None
        if pipeline.is_paper_scene(scene):
            step("L1 model at every fill fraction of Table 5")
            fill_curve = [pipeline.damping_by_fill(table, scene.patches[0].fill, f"this run (virtual test {fidelity})")]
            t5_nc = cache / "table5_model.nc"
            if t5_nc.is_file():
                model_t5 = xr.load_dataset(t5_nc, engine="h5netcdf")
                reused.append("table5_model.nc")
            else:
                model_t5 = table5(fills=[f for f in load_damping_table()["fill_fraction"].values if f > 0])
                write_netcdf(model_t5, t5_nc)
            if np.isfinite(model_t5["ours"].values).any():
                fill_curve.append(model_t5["ours"].assign_attrs(label="L1 model (hcdamp reproduce table5)"))
            notes += [f"L1 at fill {f:g}: {n}" for f, n in zip(model_t5["fill_fraction"].values, model_t5["note"].values)
                      if n]
        sensors_csv = cache / "sensors.csv"
        with atomic_path(sensors_csv) as tmp:
            tmp.write_text(to_sensors_csv(sensors))
        fill = scene.patches[0].fill if scene.patches else 0.0
        q = shlex.quote  # the commands are shell lines: a folder with a space stays one argument
        again = "".join([f" --duration {float(duration_s):g}" if duration_s is not None else "",
                         f" --noise {noise:g}" if noise != NOISE else "", f" --seed {seed}" if seed else ""])
        commands = [f"hcdamp demo --out {q(str(out))}{again}   # this report, end to end (cache {cache})",
                    f"hcdamp simulate --fidelity {fidelity} --fill {fill:g} --json   # the virtual test's modes"]
        commands += settings.commands(recording=q(str(rec_nc)), frf=q(str(cache / "frf.nc")))
        commands += [f"hcdamp simulate --fidelity L0 --fill {fill:g} --json   # the model",
                     f"hcdamp expand {q(str(cache / ('modes_' + table.attrs['primary_method'] + '.nc')))} "
                     f"--model builtin --mesh {scene.mesh} --sensors {q(str(sensors_csv))} "
                     f"--method {settings.expansion} --json",
                     "hcdamp reproduce table5   # Table 5 at every fill fraction (L1)"]
        inputs = pipeline.report_inputs(
            test, model, sensors, settings, expanded=expanded, correlation=corr, timings=timings,
            fill_curve=fill_curve, commands=commands,
            warnings_=[f"virtual test: {fidelity} modal model of the scene ({truth.attrs['source']}), swept exactly "
                       f"by ema.synth with {noise:.1%} RMS white measurement noise"] + notes,
            title=f"hcdamp demo: paper plate, fill {fill:.0%} - virtual test {fidelity} vs L0 model",
            extra_settings={"scene": exc.describe(), "virtual test": f"{fidelity} ({truth.sizes['mode']} modes swept)",
                            "noise": f"{noise:.1%} of channel RMS, seed {seed}", "recording": f"{rec_nc} ; {rec_uff}",
                            "mesh": scene.mesh},
        )
        step("report")
        paths = write_report(inputs, out)
    finally:
        bar.close()
    return {"report": paths["html"], "pdf": paths["pdf"], "recording_nc": rec_nc, "recording_uff": rec_uff,
            "fidelity": fidelity, "cache": cache, "reused": reused, "wall_s": time.time() - wall,
            "table": paths["table"]}
