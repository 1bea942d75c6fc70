"""One entry to the simulators: ``simulate(scene, fidelity=...)`` at L0, L1 or L2, one result shape.

:func:`simulate` resolves the scene's choices into a plan (:func:`hcdamp.dem.coupling.plan.plan`;
``fidelity="auto"`` picks the cheapest valid level) and runs it (:func:`run_plan`):

* **L0** :func:`hcdamp.dem.coupling.lumped.simulate_l0` - the loaded plate's modes and FRFs;
* **L1** :func:`hcdamp.dem.coupling.harmonic.solve_scene` - harmonic balance with the
  describing-function maps (one or two harmonics, as planned);
* **L2** :func:`hcdamp.dem.coupling.transient.simulate_l2` - the coupled transient's virtual
  recording, with the plan's ``n_rep`` and modes.

Every level returns a :mod:`hcdamp.data.datasets.simulation` result: the FRFs at the sensors over
the band, the excited modes (frequency, damping ratio, label, reason where an estimate failed),
the plan and its reasons in attrs; L2 also its recording.  ``dem`` does not import ``ema``: the
modes and FRFs of an L2 recording come from a test-like identification the caller passes
(``identify``, as :func:`hcdamp.validation.simulate.run_fidelity` does); without it they are NaN
with the reason said.
"""

import numpy as np

from hcdamp.data.datasets.simulation import make_simulation
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling.excitation import band_lines
from hcdamp.dem.coupling.plan import plan as make_plan

#: Why an L2 result without an identification has no modes or FRFs.
L2_NOT_IDENTIFIED = ("L2 modes and FRFs come from the modal identification of the recording "
                     "(hcdamp.validation.simulate.run_fidelity); not identified here")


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


def simulate(scene, fidelity="auto", *, harmonics=None, resolution_hz=0.5, plan=None, identify=None, **l2):
    """Simulate `scene` at `fidelity` and return the result in the simulation contract.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    fidelity : {"auto", "L0", "L1", "L2"}
        ``"auto"``: the cheapest level whose validity limits hold (the plan's reason says why).
    harmonics : {None, 1, 2}
        L1's harmonics (None: as planned, 1 unless the second harmonic matters under ``auto``).
    resolution_hz : float
        FRF line spacing, Hz.
    plan : dem.coupling.plan.Plan, optional
        A plan of `scene` to run (then `fidelity` and `harmonics` are its own).
    identify : callable, optional
        L2: ``identify(recording) -> (modes, frf)``, the test-like identification (list of mode
        dicts; an FRF Dataset with ``frf(frequency, response, reference)``).
    **l2
        L2 options of :func:`hcdamp.dem.coupling.transient.simulate_l2` (``checkpoint``,
        ``resume``, ``progress``, ``checkpoint_every_s``, ``keep_checkpoint``).

    Returns
    -------
    xarray.Dataset
        :func:`hcdamp.data.datasets.simulation.make_simulation` layout.
    """
    return run_plan(plan or make_plan(scene, fidelity, harmonics), resolution_hz=resolution_hz,
                    identify=identify, **l2)[0]


def run_plan(p, *, resolution_hz=0.5, identify=None, **l2):
    """Run a plan; return ``(result, native)``: the simulation result and the level's own output.

    ``native`` is the L0/L1 FRF Dataset (``frf`` schema, as :func:`hcdamp.dem.coupling.lumped.simulate_l0`
    and :func:`hcdamp.dem.coupling.harmonic.solve_scene` return it) or the L2 recording.
    """
    if not resolution_hz > 0:
        raise InputError(f"the FRF resolution must be positive, got {resolution_hz} Hz")
    if l2 and p.fidelity != "L2":
        raise InputError(f"{', '.join(sorted(l2))} apply to fidelity L2 only")
    scene = p.scene
    labels = list(scene.excited_damping)
    sensors = scene.sensor_table()
    recording = None
    if p.fidelity == "L0":
        from hcdamp.dem.coupling.lumped import simulate_l0

        model, native = simulate_l0(scene, resolution_hz=resolution_hz, plate=p.plate)
        modes = excited_modes(model, labels)
        freq, H, source = native["frequency"].values, native["frf"].values[:, :, 0], "model (L0 loaded plate)"
        mass = native.attrs["particle_mass_kg"]
    elif p.fidelity == "L1":
        from hcdamp.dem.coupling.harmonic import solve_scene

        native, model = solve_scene(scene, resolution_hz=resolution_hz, harmonics=p.harmonics,
                                    plate_and_modes=p.plate_and_modes)
        modes = excited_modes(model, labels)
        freq, H = native["frequency"].values, native["frf"].values[:, :, 0]
        source = f"model (L1 harmonic balance, {p.harmonics} harmonic{'s' if p.harmonics == 2 else ''})"
        mass = native.attrs["particle_mass_kg"]
    else:
        from hcdamp.dem.coupling.transient import simulate_l2

        native = recording = simulate_l2(scene, n_rep=p.n_rep, plate_and_modes=p.plate_and_modes, **l2)
        if native is None:  # stopped early (stop_after_chunks): nothing to report
            return None, None
        mass = native.attrs.get("particle_mass_kg", sum(scene.particle_mass_kg(q) for q in scene.patches))
        if identify is None:
            freq = band_lines(scene.excitation, resolution_hz)
            H = np.full((freq.size, sensors.sizes["channel"]), np.nan + 0j)
            modes = [{"label": lab, "frequency_hz": None, "damping_ratio": None, "reason": L2_NOT_IDENTIFIED}
                     for lab in labels]
            source = L2_NOT_IDENTIFIED
        else:
            modes, frf = identify(native)
            freq = frf["frequency"].values
            names = [str(c) for c in sensors["channel"].values]
            est = frf["frf"].sel(reference="base") if "reference" in frf["frf"].dims else frf["frf"]
            have = [str(r) for r in est["response"].values]
            H = np.full((freq.size, len(names)), np.nan + 0j)
            for j, n in enumerate(names):
                if n in have:
                    H[:, j] = est.sel(response=n).values
            source = "estimated from the recording (test-like EMA)"
            modes = [dict(m, reason=m.get("reason", "") or ("" if m.get("damping_ratio") is not None
                                                            else "the identification gave no damping ratio"))
                     for m in modes]
    result = make_simulation(freq, H, sensors["channel"].values, sensors["x"].values, sensors["y"].values, modes,
                             fidelity=p.fidelity, plan=p.to_dict(), particle_mass_kg=mass, frf_source=source,
                             recording=recording)
    return result, native


__all__ = ["simulate", "run_plan", "excited_modes", "band", "L2_NOT_IDENTIFIED"]
