"""Run a scene at fidelity L0, L1 or L2 and name its modes: the one path behind
``hcdamp simulate``, ``hcdamp sweep`` and the studies.

L0 and L1 return model modes directly (L0: the loaded plate's eigenproblem; L1: the
harmonic-balance surrogate of :mod:`dem.coupling.harmonic`).  L2 writes a virtual
recording and, like a real test, identifies its modes through the EMA pipeline
(:func:`ema.frf.estimate_frf`, then :func:`ema.modal.identify`).

Output files by suffix (:func:`write_output`): ``.uff`` / ``.unv`` as Universal File
dataset 58b (L2: the recording's time histories, float32; L0/L1: the FRFs, complex
double), anything else as NetCDF.
"""

from pathlib import Path

import numpy as np

from data.atomic import write_netcdf
from data.errors import InputError

FIDELITIES = ("L0", "L1", "L2")
#: Output suffixes written as Universal File dataset 58b (the rest: NetCDF).
UFF_SUFFIXES = (".uff", ".unv")


def write_output(data, output):
    """Write a recording or an FRF Dataset to `output`: UFF 58b by suffix (:data:`UFF_SUFFIXES`), else NetCDF.

    Atomic either way (nothing half-written on failure).
    """
    if Path(output).suffix.lower() not in UFF_SUFFIXES:
        write_netcdf(data, output)
    elif data.attrs.get("schema") == "recording":
        from ema.uff import write_recording_uff

        write_recording_uff(data, output)
    else:
        from ema.uff import write_frf_uff

        write_frf_uff(data, output, binary=True)


def excited_modes(modes, labels):
    """The rows of a modes Dataset whose label is in `labels` (lowest frequency per label).

    Returns
    -------
    list of dict
        ``frequency_hz``, ``damping_ratio``, ``label``, ascending in frequency.
    """
    out = []
    for label in labels:
        hits = np.flatnonzero(modes.label.values == label)
        if hits.size:
            k = int(hits[0])
            out.append({"frequency_hz": float(modes.frequency.values[k]),
                        "damping_ratio": float(modes.damping_ratio.values[k]), "label": label})
    return sorted(out, key=lambda m: m["frequency_hz"])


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
    if fidelity == "L2":
        out["n_rep"] = [scene.n_rep(p) for p in scene.patches]
        out["cells_per_representative"] = [scene.cells_per_representative(p) for p in scene.patches]
    elif data is not None:  # L0 mass lumps or L1 harmonic-balance points, each for its share of the cells
        points = np.broadcast_to(np.asarray(data.attrs["points_per_patch"]), (len(scene.patches),))
        out["points_per_patch"] = [int(n) for n in points]
        out["cells_per_representative"] = [p.cells / int(n) for p, n in zip(scene.patches, points)]
        out["particle_mass_kg"] = float(data.attrs["particle_mass_kg"])
    return out


def run_fidelity(scene, fidelity, *, resolution_hz=0.5, method="lscf", output=None, checkpoint=None,
                 resume=False, progress=True, harmonics=1, checkpoint_every_s=None):
    """Simulate `scene` at `fidelity` and return its excited modes.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    fidelity : {"L0", "L1", "L2"}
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
        :data:`dem.coupling.transient.CHECKPOINT_EVERY_S`).
    progress : bool
        L2: tqdm progress bar on stderr.
    harmonics : {1, 2}
        L1 only: 2 adds the cells' second harmonic (two-harmonic maps needed).

    Returns
    -------
    modes : list of dict
        ``frequency_hz``, ``damping_ratio`` (and ``damping_ratio_ci``, ``label`` where known).
    data : xarray.Dataset
        The recording (L2) or the FRFs (L0, L1).
    info : dict
        :func:`representation` of the run.
    """
    if fidelity not in FIDELITIES:
        raise InputError(f"fidelity must be one of {', '.join(FIDELITIES)}, got {fidelity!r}")
    if resolution_hz <= 0:
        raise InputError(f"the FRF resolution must be positive, got {resolution_hz} Hz")
    if resume and fidelity != "L2":
        raise InputError("resume applies to fidelity L2 only")
    if checkpoint_every_s is not None and fidelity != "L2":
        raise InputError("the checkpoint interval applies to fidelity L2 only")
    if harmonics != 1 and fidelity != "L1":
        raise InputError("harmonics applies to fidelity L1 only")
    labels = list(scene.excited_damping)
    if fidelity == "L0":
        from dem.coupling.lumped import simulate_l0

        model, data = simulate_l0(scene, resolution_hz=resolution_hz)
        modes = excited_modes(model, labels)
    elif fidelity == "L1":
        from dem.coupling.harmonic import solve_scene

        data, model = solve_scene(scene, resolution_hz=resolution_hz, harmonics=harmonics)
        modes = excited_modes(model, labels)
    else:
        data = _simulate_l2(scene, output, checkpoint, resume, progress, checkpoint_every_s)
        modes = _identify_l2(scene, data, resolution_hz, method)
    if output is not None and fidelity != "L2":
        write_output(data, output)
    return modes, data, representation(scene, fidelity, data)


def _simulate_l2(scene, output, checkpoint, resume, progress, checkpoint_every_s=None):
    from dem.coupling.transient import CHECKPOINT_EVERY_S, simulate_l2

    if checkpoint is None and output is not None:
        checkpoint = str(output) + ".ckpt.npz"
    if resume and checkpoint is None:
        raise InputError("resuming needs a checkpoint path or an output path (checkpoint OUT.ckpt.npz)")
    if resume and not Path(checkpoint).exists():
        raise InputError(f"no checkpoint to resume at {checkpoint}")
    every = CHECKPOINT_EVERY_S if checkpoint_every_s is None else checkpoint_every_s
    rec = simulate_l2(scene, checkpoint=checkpoint, resume=resume, progress=progress, checkpoint_every_s=every,
                      keep_checkpoint=True)
    if output is not None:  # the recording first: it is the test's raw data, whatever the identification says
        write_output(rec, output)
    if checkpoint is not None:  # only now: a kill before the recording is stored still resumes
        from dem.coupling.checkpoint import remove_checkpoint

        remove_checkpoint(checkpoint)
    return rec


def _identify_l2(scene, rec, resolution_hz, method):
    """Modes of a virtual recording, each named by shape after the loaded plate's (L0) mode it matches.

    The label is that of the retained L0 mode with the largest MAC at the sensors (a shape
    match, not the nearest frequency: a heavily damped bed shifts the frequencies by more
    than the spacing of neighbouring modes); ``mac`` says how well it matched.
    """
    from dem.coupling.lumped import loaded_modes
    from dem.coupling.modal import sensor_rows
    from ema.frf import estimate_frf
    from ema.mac import mac
    from ema.modal import identify

    exc = scene.excitation
    lo, hi = (min(exc.frequencies_hz), max(exc.frequencies_hz)) if exc.kind == "stepped-sine" else \
        sorted((exc.f0_hz, exc.f1_hz))
    frf = estimate_frf(rec, reference="base", resolution=resolution_hz, band=(lo, hi))
    found = identify(frf, method=method)
    plate, l0 = loaded_modes(scene)
    sensors = scene.sensor_table()
    channels = [str(c) for c in found.shape.coords["channel"].values]
    rows = sensor_rows(plate, l0, sensors.sel(channel=channels))
    match = mac(found.shape.values.T, rows) if found.sizes["mode"] else np.zeros((0, rows.shape[1]))
    modes = []
    for k in range(found.sizes["mode"]):
        entry = {"frequency_hz": float(found.frequency.values[k]),
                 "damping_ratio": float(found.damping_ratio.values[k])}
        if "damping_ratio_ci" in found:
            entry["damping_ratio_ci"] = [float(v) for v in np.ravel(found.damping_ratio_ci.values[k])]
        best = int(np.argmax(match[k]))
        entry["label"] = str(l0.label.values[best])
        entry["mac"] = float(match[k, best])
        modes.append(entry)
    return modes
