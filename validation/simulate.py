"""Run a scene at fidelity L0, L1 or L2 and name its modes: the one path behind
``hcdamp simulate``, ``hcdamp sweep`` and the studies.

L0 and L1 return model modes directly (L0: the loaded plate's eigenproblem; L1: the
harmonic-balance surrogate of :mod:`hcdamp.dem.coupling.harmonic`).  L2 writes a virtual
recording and, like a real test, identifies its modes through the EMA pipeline
(:func:`hcdamp.ema.frf.estimate_frf` — per dwell for a stepped sine — then
:func:`hcdamp.ema.modal.identify`); what that needs of the scene is checked before the transient
is computed (:func:`l2_identification_problem`).

Output files by suffix (:func:`write_output`): ``.uff`` / ``.unv`` as Universal File
dataset 58b (L2: the recording's time histories, float32; L0/L1: the FRFs, complex
double), anything else as NetCDF.
"""

import warnings
from pathlib import Path

import numpy as np

from hcdamp.data.atomic import write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.excitation import band, dwell_table
from hcdamp.dem.coupling.simulate import excited_modes  # noqa: F401  (re-exported: its home is dem.coupling.simulate)

#: Levels of :func:`run_fidelity`; "auto" is the plan's choice (:func:`hcdamp.dem.coupling.plan.choose_fidelity`).
FIDELITIES = ("auto", "L0", "L1", "L2")
#: Welch overlap of the L2 identification (``ema.frf.estimate_frf``'s default).
L2_OVERLAP = 2 / 3
#: Output suffixes written as Universal File dataset 58b (the rest: NetCDF).
UFF_SUFFIXES = (".uff", ".unv")


def write_output(data, output):
    """Write a recording or an FRF Dataset to `output`: UFF 58b by suffix (:data:`UFF_SUFFIXES`), else NetCDF.

    Atomic either way (nothing half-written on failure).
    """
    if Path(output).suffix.lower() not in UFF_SUFFIXES:
        write_netcdf(data, output)
    elif data.attrs.get("schema") == "recording":
        from hcdamp.ema.uff import write_recording_uff

        write_recording_uff(data, output)
    else:
        from hcdamp.ema.uff import write_frf_uff

        write_frf_uff(data, output, binary=True)


def representation(scene, fidelity, data=None):
    """How the particles act on the plate in a run: explicit in every result.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    fidelity : {"L0", "L1", "L2"}
    data : xarray.Dataset, optional
        The run's FRFs (L0, L1), whose attrs say how many points sample each patch.

    Returns
    -------
    dict
        ``particles_per_cell`` and ``cells_per_representative`` (one entry per patch),
        ``particle_mass_kg`` (total acting on the plate), and for L2 ``n_rep`` (simulated
        cells per patch) or for L0/L1 ``points_per_patch``.
    """
    out = {
        "particles_per_cell": [p.particles_per_cell for p in scene.patches],
        "particle_mass_kg": float(sum(scene.particle_mass_kg(p) for p in scene.patches)),
    }
    if fidelity == "L2":  # the counts the run resolved (recording attrs), not a second resolution
        out["n_rep"] = [int(n) for n in np.atleast_1d(data.attrs["n_rep"])]
        out["cells_per_representative"] = [float(c) for c in np.atleast_1d(data.attrs["cells_per_representative"])]
    elif data is not None:  # L0 mass lumps or L1 harmonic-balance points, each for its share of the cells
        points = np.broadcast_to(np.asarray(data.attrs["points_per_patch"]), (len(scene.patches),))
        out["points_per_patch"] = [int(n) for n in points]
        out["cells_per_representative"] = [p.cells / int(n) for p, n in zip(scene.patches, points)]
        out["particle_mass_kg"] = float(data.attrs["particle_mass_kg"])
    return out


def l2_identification_problem(scene, resolution_hz):
    """Why the virtual recording of an L2 run of `scene` could not be identified, before simulating it.

    Checks what the FRF estimate and the identification of :func:`_identify_l2` need and the
    scene fixes: for a stepped sine, whole cycles left in every dwell after its transient
    (:func:`hcdamp.ema.dwell.check_schedule`) and :data:`hcdamp.ema.modal.MIN_LINES` dwell frequencies; for
    sweeps and random excitation, one Welch segment of ``1/resolution_hz`` s in the excitation
    and :data:`hcdamp.ema.modal.MIN_LINES` lines in the band.

    Returns
    -------
    str or None
        The reason (one sentence with the numbers), or None if the run can be identified.
    """
    from hcdamp.ema import dwell, spectra
    from hcdamp.ema.modal import MIN_LINES

    exc = scene.excitation
    lo, hi = band(exc)
    if exc.kind == "stepped-sine":
        try:
            dwell.check_schedule(dwell_table(exc), scene.fs, where="stepped-sine excitation")
        except InputError as error:
            return str(error)
        n_lines = len(set(exc.frequencies_hz))
        if n_lines < MIN_LINES:
            return (f"stepped-sine excitation has {n_lines} dwell frequencies; the sine-dwell FRF has one line "
                    f"per frequency and the modal identification needs at least {MIN_LINES}")
        return None
    try:
        spectra.segment_layout(int(round(exc.duration_s * scene.fs)), scene.fs, resolution_hz, L2_OVERLAP)
    except InputError as error:
        return f"{exc.kind} excitation: {error}"
    n_lines = int(np.floor(hi / resolution_hz + 1e-9) - np.ceil(lo / resolution_hz - 1e-9)) + 1
    if n_lines < MIN_LINES:
        return (f"{exc.kind} excitation: band {lo:g}-{hi:g} Hz at {resolution_hz:g} Hz resolution holds {n_lines} "
                f"lines; the modal identification needs at least {MIN_LINES}")
    return None


def run_fidelity(scene, fidelity, *, resolution_hz=0.5, method="lscf", output=None, checkpoint=None,
                 resume=False, progress=True, harmonics=None, source="scene", checkpoint_every_s=None):
    """Simulate `scene` at `fidelity` and return its excited modes.

    A thin wrapper over the plan and the one simulator interface
    (:func:`hcdamp.dem.coupling.plan.plan`, :func:`hcdamp.dem.coupling.simulate.run_plan`): it adds
    the test-like identification of an L2 recording and the output file.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    fidelity : {"auto", "L0", "L1", "L2"}
        ``"auto"``: the cheapest level whose validity limits hold (``info["plan"]`` says why).
    resolution_hz : float
        FRF line spacing, Hz.
    method : {"lscf", "half-power", "circle"}
        L2 only: the modal identification applied to the virtual recording.
    output : path, optional
        Where to write the recording (L2; written before identification, so it survives a
        failed identification) or the FRFs (L0, L1); by suffix (:func:`write_output`).
    checkpoint : path, optional
        L2 checkpoint file (default ``OUTPUT.ckpt.npz`` when `output` is given).
    resume : bool
        L2: continue a killed run from its checkpoint.
    checkpoint_every_s : float, optional
        L2: wall-clock seconds between checkpoints (default
        :data:`hcdamp.dem.coupling.transient.CHECKPOINT_EVERY_S`).
    progress : bool
        L2: tqdm progress bar on stderr.
    harmonics : {None, 1, 2}
        L1 only: 2 adds the cells' second harmonic (two-harmonic maps needed); None: 1 at L1,
        and as the plan decides with ``"auto"``.
    source : str
        The scene file, named in messages.

    Raises
    ------
    InputError
        Bad arguments; for L2 without `output`, a scene whose recording could not be
        identified (:func:`l2_identification_problem`), before anything is simulated.  With
        `output` the recording is the product and is computed anyway, with a warning.

    Returns
    -------
    modes : list of dict
        ``frequency_hz``, ``damping_ratio`` (and ``damping_ratio_ci``, ``label`` where known).
    data : xarray.Dataset
        The recording (L2) or the FRFs (L0, L1).
    info : dict
        :func:`representation` of the run, and ``plan``
        (:meth:`hcdamp.dem.coupling.plan.Plan.to_dict`: the fidelity run and why).
    """
    from hcdamp.dem.coupling.plan import plan as make_plan
    from hcdamp.dem.coupling.simulate import run_plan

    if fidelity not in FIDELITIES:
        raise InputError(f"fidelity must be one of {', '.join(FIDELITIES)}, got {fidelity!r}")
    if resolution_hz <= 0:
        raise InputError(f"the FRF resolution must be positive, got {resolution_hz} Hz")
    if resume and fidelity not in ("L2", "auto"):
        raise InputError("resume applies to fidelity L2 only")
    if checkpoint_every_s is not None and fidelity not in ("L2", "auto"):
        raise InputError("the checkpoint interval applies to fidelity L2 only")
    if harmonics not in (1, None) and fidelity not in ("L1", "auto"):
        raise InputError("harmonics applies to fidelity L1 only")
    if fidelity == "L2":  # refuse an unidentifiable run before anything is solved
        _l2_precheck(scene, resolution_hz, output, source)
    p = make_plan(scene, fidelity, harmonics=harmonics if fidelity in ("L1", "auto") else None)
    level = p.fidelity
    if resume and level != "L2":
        raise InputError(f"resume applies to fidelity L2 only (the plan chose {level}: {p.reason})")
    if checkpoint_every_s is not None and level != "L2":
        raise InputError(f"the checkpoint interval applies to fidelity L2 only (the plan chose {level}: {p.reason})")
    if level != "L2":
        result, data = run_plan(p, resolution_hz=resolution_hz)
        modes = modes_of(result)
        if output is not None:
            write_output(data, output)
        return modes, data, dict(representation(scene, level, data), plan=p.to_dict())
    if fidelity == "auto":
        _l2_precheck(scene, resolution_hz, output, source)
    checkpoint = _l2_checkpoint(output, checkpoint, resume)
    found = {}

    def identify(rec):  # the recording first: it is the test's raw data, whatever the identification says
        _store_l2(rec, output, checkpoint)
        found["modes"], frf = _identify_l2_frf(scene, rec, resolution_hz, method)
        return found["modes"], frf

    from hcdamp.dem.coupling.transient import CHECKPOINT_EVERY_S

    every = CHECKPOINT_EVERY_S if checkpoint_every_s is None else checkpoint_every_s
    _, data = run_plan(p, resolution_hz=resolution_hz, identify=identify, checkpoint=checkpoint, resume=resume,
                       progress=progress, keep_checkpoint=True, checkpoint_every_s=every)
    return found["modes"], data, dict(representation(scene, "L2", data), plan=p.to_dict())


def _l2_precheck(scene, resolution_hz, output, source):
    """Refuse (no `output`) or warn about (with it) an L2 run whose recording could not be identified."""
    problem = l2_identification_problem(scene, resolution_hz)
    if problem and output is None:
        raise InputError(f"{source}: {problem}; nothing simulated")
    if problem:
        warnings.warn(f"{source}: {problem}; the recording is written to {output} but its identification "
                      f"will fail", RuntimeWarning, stacklevel=3)


def modes_of(result):
    """The excited modes of a simulation result as the list of dicts :func:`run_fidelity` returns."""
    out = []
    for k in range(result.sizes["mode"]):
        z = float(result["mode_damping_ratio"].values[k])
        entry = {"frequency_hz": float(result["mode_frequency"].values[k]),
                 "damping_ratio": z if np.isfinite(z) else None, "label": str(result["label"].values[k])}
        if str(result["mode_reason"].values[k]):
            entry["reason"] = str(result["mode_reason"].values[k])
        out.append(entry)
    return out


def _l2_checkpoint(output, checkpoint, resume):
    """The L2 checkpoint path (default ``OUTPUT.ckpt.npz``), checked for a resume."""
    if checkpoint is None and output is not None:
        checkpoint = str(output) + ".ckpt.npz"
    if resume and checkpoint is None:
        raise InputError("resuming needs a checkpoint path or an output path (checkpoint OUT.ckpt.npz)")
    if resume and not Path(checkpoint).exists():
        raise InputError(f"no checkpoint to resume at {checkpoint}")
    return checkpoint


def _store_l2(rec, output, checkpoint):
    """Write the recording (if `output`), then remove the checkpoint: a kill before the write still resumes."""
    if output is not None:
        write_output(rec, output)
    if checkpoint is not None:
        from hcdamp.dem.coupling.checkpoint import remove_checkpoint

        remove_checkpoint(checkpoint)


def _simulate_l2(scene, output, checkpoint, resume, progress, checkpoint_every_s=None):
    from hcdamp.dem.coupling.transient import CHECKPOINT_EVERY_S, simulate_l2

    checkpoint = _l2_checkpoint(output, checkpoint, resume)
    every = CHECKPOINT_EVERY_S if checkpoint_every_s is None else checkpoint_every_s
    rec = simulate_l2(scene, checkpoint=checkpoint, resume=resume, progress=progress, checkpoint_every_s=every,
                      keep_checkpoint=True)
    _store_l2(rec, output, checkpoint)
    return rec


def _identify_l2(scene, rec, resolution_hz, method):
    """Modes of a virtual recording (:func:`_identify_l2_frf` without its FRFs)."""
    return _identify_l2_frf(scene, rec, resolution_hz, method)[0]


def _identify_l2_frf(scene, rec, resolution_hz, method):
    """Modes of a virtual recording, each named by shape after the loaded plate's (L0) mode it matches, and its FRFs.

    The label is that of the retained L0 mode with the largest MAC at the sensors (a shape
    match, not the nearest frequency: a heavily damped bed shifts the frequencies by more
    than the spacing of neighbouring modes); ``mac`` says how well it matched.
    """
    from hcdamp.dem.coupling.lumped import loaded_modes
    from hcdamp.dem.coupling.modal import sensor_rows
    from hcdamp.ema.frf import estimate_frf
    from hcdamp.ema.mac import mac
    from hcdamp.ema.modal import identify

    exc = scene.excitation
    # a stepped sine is estimated per dwell (the scene's schedule: the recording starts with the excitation)
    frf = estimate_frf(rec, reference="base", resolution=resolution_hz, band=band(exc), dwells=dwell_table(exc))
    found = identify(frf, method=method)
    plate, l0 = loaded_modes(scene)
    sensors = scene.sensor_table()
    channels = [str(c) for c in found.shape.coords["channel"].values]
    rows = sensor_rows(plate, l0, sensors.sel(channel=channels))
    match = mac(found.shape.values.T, rows) if found.sizes["mode"] else np.zeros((0, rows.shape[1]))
    modes = []
    for k in range(found.sizes["mode"]):
        z = float(found.damping_ratio.values[k])
        entry = {"frequency_hz": float(found.frequency.values[k]),
                 "damping_ratio": z if np.isfinite(z) else None}  # a failed estimate is null (JSON has no NaN)
        if "damping_ratio_ci" in found:
            ci = [float(v) for v in np.ravel(found.damping_ratio_ci.values[k])]
            entry["damping_ratio_ci"] = ci if np.all(np.isfinite(ci)) else None
        if "reason" in found and str(found.reason.values[k]):
            entry["reason"] = str(found.reason.values[k])
        best = int(np.argmax(match[k]))
        entry["label"] = str(l0.label.values[best])
        entry["mac"] = float(match[k, best])
        modes.append(entry)
    return modes, frf
