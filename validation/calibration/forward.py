"""The calibration's forward model: L1 on a scene with the parameters applied, read like a test.

One evaluation solves the scene's L1 harmonic balance
(:func:`hcdamp.dem.coupling.harmonic.solve_scene`) with the patches' maps transformed by
:func:`hcdamp.validation.calibration.parameters.parameterised_map` and the drive scaled,
then reads each excited mode's damping with the like-for-like estimators of the
hypotheses study (:mod:`hcdamp.validation.studies.hypotheses`: its bands
:func:`~hcdamp.validation.studies.hypotheses.mode_bands`, the raw-peak half-power reading
:func:`~hcdamp.validation.studies.hypotheses.half_power_peak`) beside the linearised value.

Only the estimators that cost no more than the harmonic balance itself are offered:
``half-power-peak`` (the source paper's -3 dB reading of the transmissibility peak; the
default) and ``linearised``.  The EMA-path estimators (``half-power``, ``circle``,
``lscf`` through :func:`hcdamp.ema.modal.identify`) take 7-15 s per evaluation on the
paper scene, against 0.3 s for the solve: a grid posterior needs hundreds of evaluations.

The spread of the two estimators is the model's identification uncertainty
(:func:`observation`): half their log difference, the standard deviation of two values.
"""

from dataclasses import dataclass, replace

import numpy as np

#: Line spacing of the forward model, Hz.  At 1 Hz the linearised and half-power-peak values
#: are within 1% of the 0.5 Hz ones on the paper scene (a = 1/7, 1/2, 1); at 2 Hz up to 5% off.
FORWARD_RESOLUTION_HZ = 1.0
#: Estimators the calibration can use (the first is the default).
ESTIMATORS = ("half-power-peak", "linearised")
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
    from hcdamp.dem.coupling.modal import modal_plate
    from hcdamp.dem.coupling.surrogate import load_map

    exc = scene.excitation
    if exc.kind == "random":
        raise InputError("calibration needs a sweep or stepped-sine excitation (L1), not random")
    if exc.kind == "stepped-sine":
        f = np.sort(np.asarray(exc.frequencies_hz, float))
    else:
        lo, hi = sorted((exc.f0_hz, exc.f1_hz))
        f = np.arange(lo, hi + 1e-9, resolution_hz)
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
    from hcdamp.validation.calibration.parameters import parameterised_map
    from hcdamp.validation.studies.hypotheses import half_power_peak, mode_bands, peak_transmissibility

    exc = rig.scene.excitation
    scene = replace(rig.scene, excitation=replace(exc, amplitude_g=exc.amplitude_g * params["drive_factor"]))
    maps = [parameterised_map(m, params["acting_mass_fraction"], params["dissipation_scale"]) for m in rig.maps]
    with warnings.catch_warnings():  # map-range and convergence warnings of a grid node are not the user's
        warnings.simplefilter("ignore")
        sol, md = solve_scene(scene, maps=maps, frequency_hz=rig.frequency_hz, plate_and_modes=rig.plate_and_modes)
        fr = md["frequency"].values
        lin = np.where(md["resolved"].values, md["damping_ratio"].values, np.nan)
        bands = mode_bands(fr, rig.frequency_hz[0], rig.frequency_hz[-1])
        sensor = np.nanargmax(peak_transmissibility(sol, bands), axis=1)
        hpp, _ = half_power_peak(sol, bands, sensor)
    return {"labels": [str(x) for x in md["label"].values], "frequency_hz": fr,
            "linearised": lin, "half-power-peak": np.asarray(hpp, float)}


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
        Natural log of the damping ratio (NaN where no estimator gave a number).
    ident_sd : numpy.ndarray
        Half the absolute log difference of the two estimators; :data:`FALLBACK_IDENT_SD`
        where the chosen one failed and the other stands in.
    fallback : numpy.ndarray of bool
        Where the chosen estimator failed.
    """
    other = [e for e in ESTIMATORS if e != estimator][0]
    a = np.log(np.asarray(result[estimator], float))
    b = np.log(np.asarray(result[other], float))
    fallback = ~np.isfinite(a) & np.isfinite(b)
    log_zeta = np.where(fallback, b, a)
    sd = np.where(np.isfinite(a) & np.isfinite(b), 0.5 * np.abs(a - b), FALLBACK_IDENT_SD)
    return log_zeta, sd, fallback
