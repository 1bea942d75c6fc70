"""The calibration's forward model: L1 on a scene with the parameters applied, read like a test.

One evaluation solves the scene's L1 harmonic balance
(:func:`hcdamp.dem.coupling.harmonic.solve_scene`) with the patches' maps transformed by
:func:`hcdamp.validation.calibration.parameters.parameterised_map` and the drive scaled,
then reads each excited mode's damping from the solved FRFs with the one identification
protocol of :mod:`hcdamp.ema.protocol` (its bands :func:`~hcdamp.ema.protocol.mode_bands`),
beside the linearised value:

* ``half-power`` (the default): the protocol's half-power identification
  (:func:`hcdamp.ema.protocol.ema_damping`), the estimator ``hcdamp modal --expect``
  applies to a measured FRF and ``hcdamp simulate`` reports as ``damping_ratio``: the
  model is read exactly as the test is.  A value the protocol warns about as one
  resonance split in two (:func:`hcdamp.ema.protocol.at_risk`) is no number here: on
  Table 5's 86.1 % fill, (3,1) read 0.026 at one grid node, against 0.017 and 0.019 at its
  neighbours, and the unwarned grid would have carried it;
* ``half-power-peak``: the -3 dB reading of the raw transmissibility peak at the sensor
  where it is highest (:func:`hcdamp.ema.protocol.half_power_peak`), without the
  protocol's compensation of neighbouring modes;
* ``linearised``: L1's eigenvalue at resonance (not an identification).

The circle fit and LSCF are not offered: with them one evaluation takes 7-15 s on the
paper scene, against 0.2-0.5 s for the solve and 0.1-0.7 s for the half-power pass, and a
grid posterior needs hundreds of evaluations.

The spread of the estimators is the model's identification uncertainty
(:func:`observation`): half the range of their log values.
"""

from dataclasses import dataclass, replace

import numpy as np

#: Line spacing of the forward model, Hz.  At 1 Hz the half-power and half-power-peak values are
#: within 0.3% of the 0.5 Hz ones on Table 5's fills at a = 1/7, 1/4, 1/2 (the linearised within 1.8%;
#: tests/bench/bench_calibrate.py, part 4); at 2 Hz up to 5% off.
FORWARD_RESOLUTION_HZ = 1.0
#: Estimators the calibration can use (the first is the default; a failed one falls back in this order).
ESTIMATORS = ("half-power", "half-power-peak", "linearised")
#: Identification standard deviation (natural-log units) used when the chosen estimator failed
#: and the other one stands in: ln(2)/2, half the factor-2 disagreement of the estimators on the
#: strongly nonlinear modes of the a-priori model (docs/notes/2026-12-19-damping-hypotheses.md).
FALLBACK_IDENT_SD = float(np.log(2.0) / 2)


@dataclass(frozen=True)
class Rig:
    """What one scene's forward evaluations share: built once by :func:`make_rig`.

    Attributes
    ----------
    scene : dem.coupling.scene.Scene
    plate_and_modes : tuple
        ``(plate, modes)`` (:func:`hcdamp.dem.coupling.modal.modal_plate`).
    maps : list of xarray.Dataset
        The a-priori map of each patch with particles.
    frequency_hz : numpy.ndarray
        The forward model's lines, Hz.
    """

    scene: object
    plate_and_modes: tuple
    maps: list
    frequency_hz: np.ndarray


def make_rig(scene, resolution_hz=FORWARD_RESOLUTION_HZ):
    """Build the modal plate, load the maps and set the lines of `scene` once."""
    from hcdamp.data.errors import InputError
    from hcdamp.dem.coupling.harmonic import frequency_lines
    from hcdamp.dem.coupling.modal import modal_plate
    from hcdamp.dem.coupling.surrogate import load_map

    exc = scene.excitation
    if exc.kind == "random":
        raise InputError("calibration needs a sweep or stepped-sine excitation (L1), not random")
    f = frequency_lines(exc, resolution_hz)
    patches = [p for p in scene.patches if p.particles_per_cell > 0]
    if not patches:
        raise InputError("the scene has no particles: no particle parameter can act")
    maps = [load_map(p.fill, p.material, scene.contact) for p in patches]
    return Rig(scene, modal_plate(scene), maps, f)


def evaluate(rig, params):
    """One forward evaluation: each excited mode's damping by each estimator.

    Parameters
    ----------
    rig : Rig
    params : dict
        Every parameter of :data:`hcdamp.validation.calibration.parameters.PARAMETERS`.

    Returns
    -------
    dict
        ``labels`` (list of str), ``frequency_hz`` (L1 linearised resonances), and per
        estimator of :data:`ESTIMATORS` an array of damping ratios (NaN: no estimate).
    """
    import warnings

    from hcdamp.dem.coupling.harmonic import solve_scene
    from hcdamp.ema.protocol import at_risk, ema_damping, half_power_peak, mode_bands, peak_transmissibility
    from hcdamp.validation.calibration.parameters import parameterised_map

    exc = rig.scene.excitation
    scene = replace(rig.scene, excitation=replace(exc, amplitude_g=exc.amplitude_g * params["drive_factor"]))
    maps = [parameterised_map(m, params["acting_mass_fraction"], params["dissipation_scale"],
                              params["free_mass_fraction"]) for m in rig.maps]
    with warnings.catch_warnings():  # map-range and convergence warnings of a grid node are not the user's
        warnings.simplefilter("ignore")
        sol, md = solve_scene(scene, maps=maps, frequency_hz=rig.frequency_hz, plate_and_modes=rig.plate_and_modes)
        fr = md["frequency"].values
        lin = np.where(md["resolved"].values, md["damping_ratio"].values, np.nan)
        bands = mode_bands(fr, rig.frequency_hz[0], rig.frequency_hz[-1])
        sensor = np.nanargmax(peak_transmissibility(sol, bands), axis=1)
        hpp, _ = half_power_peak(sol, bands, sensor)
        hp, _, warned = ema_damping(sol, "half-power", bands, fr)
        hp = np.where([at_risk(w) for w in warned], np.nan, hp)  # a split resonance: no number
    return {"labels": [str(x) for x in md["label"].values], "frequency_hz": fr, "linearised": lin,
            "half-power-peak": np.asarray(hpp, float), "half-power": np.asarray(hp, float)}


def half_log_range(logs):
    """Half the range of the finite values along axis 0 (NaN ignored), per column: for two
    estimates of one damping ratio, their standard deviation in log units."""
    finite = np.isfinite(logs)
    return 0.5 * (np.where(finite, logs, -np.inf).max(axis=0) - np.where(finite, logs, np.inf).min(axis=0))


def observation(result, estimator):
    """Log damping of each mode by `estimator`, its identification s.d., and fallbacks.

    Parameters
    ----------
    result : dict
        :func:`evaluate` output.
    estimator : str
        Of :data:`ESTIMATORS`.

    Returns
    -------
    log_zeta : numpy.ndarray
        Natural log of the damping ratio; where `estimator` failed, the first of the others
        (in :data:`ESTIMATORS` order) that gave a number; NaN where none did.
    ident_sd : numpy.ndarray
        Half the range of the finite log values of all the estimators (for two, their
        standard deviation); :data:`FALLBACK_IDENT_SD` where the chosen one failed or only
        one gave a number.
    fallback : numpy.ndarray of bool
        Where the chosen estimator failed and another stands in.
    """
    order = [estimator] + [e for e in ESTIMATORS if e != estimator and e in result]
    logs = np.log(np.stack([np.asarray(result[e], float) for e in order]))  # (estimator, mode)
    finite = np.isfinite(logs)
    first = np.argmax(finite, axis=0)
    log_zeta = np.where(finite.any(axis=0), logs[first, np.arange(logs.shape[1])], np.nan)
    fallback = ~finite[0] & finite.any(axis=0)
    sd = np.where(finite[0] & (finite.sum(axis=0) >= 2), half_log_range(logs), FALLBACK_IDENT_SD)
    return log_zeta, sd, fallback
