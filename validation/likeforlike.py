"""Like-for-like damping of a virtual test: the simulated FRFs through the EMA path a measurement takes.

For a strongly nonlinear mode "the damping ratio" is an estimator's answer, not a
property, so every simulated damping value carries the estimator that produced it.
:func:`like_for_like` takes a run of :func:`hcdamp.validation.simulate.run_fidelity` and
its bare-plate counterpart (the same scene without particles) and adds, per mode:

* ``damping_by_estimator``: ``half-power`` (the source paper's method), ``circle`` and
  ``lscf`` from :func:`hcdamp.ema.protocol.identify_expected` on the run's FRFs at the
  sensors (the one band and pole-selection protocol ``hcdamp modal`` applies to a
  measurement), and ``linearised`` (the model's own value: the L0 eigenvalue or the L1
  damped eigenvalue with the cells linearised at resonance; L2 has none); a failed
  estimate is null with its entry in ``damping_by_estimator_reason``;
* ``identification_spread`` (max - min of the finite half-power, circle and LSCF values)
  and ``identification_spread_relative`` (over their median): the identification
  uncertainty of the mode;
* the estimator-free comparison: ``peak_transmissibility`` (per sensor, in the mode's
  band), ``peak_transmissibility_bare`` (the bare plate's, in the bare mode's band) and
  ``zeta_peak_equivalent = zeta_bare * T_bare / T`` per sensor, ``peak_sensor`` (largest
  loaded peak: the sensor the single-number comparison reads);
* ``damping_ratio`` becomes the chosen estimator's value (:data:`DEFAULT_ESTIMATOR` unless
  asked otherwise), null with ``reason`` when it failed.
"""

import numpy as np

from hcdamp.data.errors import InputError
from hcdamp.ema import protocol
from hcdamp.ema.protocol import json_number

#: Keys of ``damping_by_estimator`` (the ``--estimator`` choices of ``hcdamp simulate``).
ESTIMATORS = ("half-power", "circle", "lscf", "linearised")
#: What ``damping_ratio`` reports by default: the source paper's method.
DEFAULT_ESTIMATOR = "half-power"
#: The identification estimators, run by the protocol (the spread is over these).
IDENTIFIERS = ("half-power", "circle", "lscf")
#: Bootstrap replicas per fidelity: L0/L1 FRFs are noise-free (1: intervals unused); L2's are estimated
#: from a recording (the modal default, for intervals).
BOOTSTRAP = {"L0": protocol.N_BOOTSTRAP, "L1": protocol.N_BOOTSTRAP, "L2": 40}


def l2_frf(scene, recording, resolution_hz):
    """The virtual recording's FRFs, estimated as :func:`hcdamp.validation.simulate.run_fidelity` does for L2."""
    from hcdamp.ema.frf import estimate_frf
    from hcdamp.dem.coupling.excitation import band, dwell_table

    exc = scene.excitation
    return estimate_frf(recording, reference="base", resolution=resolution_hz, band=band(exc), dwells=dwell_table(exc))


def like_for_like_run(scene, fidelity, modes, data, resolution_hz, estimator=None, bare_scene=None, run=None):
    """:func:`like_for_like` of one run, with its bare plate run here (what ``hcdamp simulate`` and ``hcdamp sweep`` do).

    The bare plate is `bare_scene` (default: `scene` with every patch at fill 0), run at L1
    for an L1 run and at L0 otherwise (linear either way; L0 takes any excitation); a run
    with no particles at L0 or L1 is its own bare plate.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
        The scene that was run.
    fidelity : {"L0", "L1", "L2"}
        The level that was run (``auto`` resolved; L1 with the second harmonic is ``"L1"``).
    modes : list of dict
        The run's modes (``frequency_hz``, ``damping_ratio``, ``label``).
    data : xarray.Dataset
        The run's FRFs (L0, L1) or its recording (L2).
    resolution_hz : float
        FRF line spacing of the run and of the bare plate's run, Hz.
    estimator : str, optional
        Of :data:`ESTIMATORS`: what ``damping_ratio`` reports (default :data:`DEFAULT_ESTIMATOR`).
    bare_scene : dem.coupling.scene.Scene, optional
        The bare plate's scene.
    run : callable, optional
        What runs the bare plate, with :func:`hcdamp.validation.simulate.run_fidelity`'s
        signature (default that function; ``hcdamp sweep`` passes a per-process cache).

    Returns
    -------
    list of dict
        :func:`like_for_like`'s.
    """
    if run is None:
        from hcdamp.validation.simulate import run_fidelity as run

    frf = l2_frf(scene, data, resolution_hz) if fidelity == "L2" else data
    if fidelity != "L2" and not any(p.particles_per_cell > 0 for p in scene.patches):
        bare_modes, bare_frf = modes, data
    else:
        bare_scene = scene.with_fill(0.0) if bare_scene is None else bare_scene
        bare_modes, bare_frf, _ = run(bare_scene, "L1" if fidelity == "L1" else "L0",
                                      resolution_hz=resolution_hz, progress=False)
    return like_for_like(modes, frf, bare_modes, bare_frf, fidelity, estimator)


def like_for_like(modes, frf, bare_modes, bare_frf, fidelity, estimator=None):
    """Per mode: the damping by every estimator, the spread, the peak transmissibilities; `damping_ratio` chosen.

    Parameters
    ----------
    modes : list of dict
        The run's modes (:func:`hcdamp.validation.simulate.run_fidelity`): ``frequency_hz``,
        ``damping_ratio``, ``label``.
    frf : xarray.Dataset
        The run's FRFs at the sensors (FRF schema; for L2 :func:`l2_frf`).
    bare_modes : list of dict
        The bare plate's excited modes (same scene without particles), by ``label``.
    bare_frf : xarray.Dataset
        The bare plate's FRFs at the same sensors.
    fidelity : {"L0", "L1", "L2"}
    estimator : str, optional
        Of :data:`ESTIMATORS`: what ``damping_ratio`` reports (default :data:`DEFAULT_ESTIMATOR`).

    Returns
    -------
    list of dict
        Copies of `modes` with the keys of the module docstring added (every existing key
        kept; ``damping_ratio`` and, for L2, ``damping_ratio_ci`` and ``reason`` follow the
        chosen estimator).

    Raises
    ------
    InputError
        Unknown estimator.
    """
    chosen = DEFAULT_ESTIMATOR if estimator is None else estimator
    if chosen not in ESTIMATORS:
        raise InputError(f"unknown estimator {chosen!r}; choose from {', '.join(ESTIMATORS)}")
    out = [dict(m) for m in modes]
    if not out:
        return out
    target = np.array([m["frequency_hz"] for m in out], float)
    ident = protocol.identify_expected(frf, target, [m.get("label", "") for m in out], methods=IDENTIFIERS,
                                       n_bootstrap=BOOTSTRAP[fidelity])
    peak = protocol.peak_transmissibility(frf, ident["band"].values)
    names = [str(s) for s in frf["response"].values]
    bare = {m["label"]: m for m in bare_modes}
    lo, hi = protocol.frf_band(bare_frf)
    bare_bands = protocol.mode_bands([m["frequency_hz"] for m in bare_modes], lo, hi) if bare_modes else []
    bare_peak = protocol.peak_transmissibility(bare_frf, bare_bands) if bare_modes else None
    bare_row = {m["label"]: k for k, m in enumerate(bare_modes)}
    bare_names = [str(s) for s in bare_frf["response"].values]
    for k, m in enumerate(out):
        rec = protocol.mode_record(ident, k)
        value, why = rec["damping_by_estimator"], rec["damping_by_estimator_reason"]
        if fidelity == "L2":
            value["linearised"] = None
            why["linearised"] = "L2 is a time-domain run: it has no linearised eigenvalue"
        else:
            value["linearised"] = json_number(m["damping_ratio"] if m["damping_ratio"] is not None else np.nan)
            if value["linearised"] is None:
                why["linearised"] = "the model gave no finite damping ratio"
        m.update(rec)
        m["peak_transmissibility"] = {n: json_number(t) for n, t in zip(names, peak[k])}
        m["peak_sensor"] = names[int(np.nanargmax(peak[k]))] if np.isfinite(peak[k]).any() else None
        label = m.get("label")
        if label in bare and bare_peak is not None:
            tb = dict(zip(bare_names, bare_peak[bare_row[label]]))
            zb = float(bare[label]["damping_ratio"])
            m["damping_ratio_bare"] = zb
            m["peak_transmissibility_bare"] = {n: json_number(tb.get(n, np.nan)) for n in names}
            m["zeta_peak_equivalent"] = {n: json_number(zb * tb.get(n, np.nan) / t) if t > 0 else None
                                         for n, t in zip(names, peak[k])}
        else:
            m["zeta_peak_equivalent"] = {n: None for n in names}
            m["zeta_peak_equivalent_reason"] = f"no bare-plate mode labelled {label!r}"
        m["estimator"] = chosen
        if fidelity == "L2" and chosen in IDENTIFIERS:  # the interval of the chosen estimate, not of another's
            ci = ident["damping_ratio_ci"].sel(estimator=chosen).values[k]
            m["damping_ratio_ci"] = [float(v) for v in ci] if np.all(np.isfinite(ci)) else None
        m["damping_ratio"] = value[chosen]
        if value[chosen] is None:
            m["reason"] = why[chosen]
        elif fidelity == "L2":
            m.pop("reason", None)  # the reason of the whole-band estimate no longer describes damping_ratio
    return out


def protocol_json(estimator=None):
    """The protocol and the chosen estimator, for the top level of ``hcdamp simulate --json``."""
    return dict(protocol.PROTOCOL, estimator=DEFAULT_ESTIMATOR if estimator is None else estimator,
                estimators=list(ESTIMATORS))


def compare(test_frf, model_frf, bare_frf, labels, model_hz, test_hz, bare_hz, zeta_bare, linearised=None,
            n_bootstrap=40):
    """Test and model through the same protocol, per mode: damping by estimator, spread, peak-equivalent.

    Parameters
    ----------
    test_frf, model_frf, bare_frf : xarray.Dataset
        Measured, model and bare-plate model transmissibilities (FRF schema).
    labels : sequence of str
        The modes compared (e.g. the scene's excited modes).
    model_hz, test_hz, bare_hz : array_like
        Expected frequency of each mode in the model, the test (e.g. its paired identified
        mode; the model's where none) and the bare plate, Hz.
    zeta_bare : array_like
        Bare-plate damping ratio of each mode.
    linearised : array_like, optional
        The model's own damping ratio of each mode (the L0/L1 eigenvalue).
    n_bootstrap : int
        Replicas of the test's identification (the model's is noise-free: one).

    Returns
    -------
    xarray.Dataset
        Over ``mode`` x ``side`` (test, model) x ``estimator`` (half-power, circle, lscf,
        linearised): ``damping_ratio``, ``reason``; over ``mode`` x ``side``:
        ``identification_spread``, ``identification_spread_relative``, ``spread_reason``
        ("" or why there is no spread), ``peak_T``, ``zeta_peak_equivalent``; over ``mode``: ``peak_T_bare``, ``sensor`` (the model's
        strongest sensor among the test's, where both sides are read), ``frequency``
        (side).  Attrs ``kind = "likeforlike"`` and the protocol.
    """
    import xarray as xr

    labels = [str(s) for s in labels]
    common = [c for c in (str(s) for s in model_frf["response"].values) if c in set(map(str, test_frf["response"].values))]
    if not common:
        raise InputError("the test and the model share no sensor: no like-for-like comparison")
    sides = {"test": (test_frf, np.asarray(test_hz, float).reshape(-1), n_bootstrap),
             "model": (model_frf, np.asarray(model_hz, float).reshape(-1), protocol.N_BOOTSTRAP)}
    M, E = len(labels), len(ESTIMATORS)
    zeta = np.full((M, 2, E), np.nan)
    reason = np.full((M, 2, E), "", dtype=object)
    spread, rel, peak_t, z_eq = (np.full((M, 2), np.nan) for _ in range(4))
    spread_why = np.full((M, 2), "", dtype=object)
    freq = np.full((M, 2), np.nan)
    ident = {}
    for j, (side, (frf, hz, nb)) in enumerate(sides.items()):
        frf = frf.sel(response=common)
        ident[side] = protocol.identify_expected(frf, hz, labels, methods=IDENTIFIERS, n_bootstrap=nb)
        zeta[:, j, :3] = ident[side]["damping_ratio"].values
        reason[:, j, :3] = ident[side]["reason"].values
        spread[:, j] = ident[side]["identification_spread"].values
        rel[:, j] = ident[side]["identification_spread_relative"].values
        spread_why[:, j] = ident[side]["spread_reason"].values
        freq[:, j] = hz
    if linearised is not None:
        zeta[:, 1, 3] = np.asarray(linearised, float)
    reason[:, 0, 3] = "a measurement has no linearised eigenvalue"
    model_peak = protocol.peak_transmissibility(model_frf.sel(response=common), ident["model"]["band"].values)
    s = np.nanargmax(model_peak, axis=1)
    rows = np.arange(M)
    test_peak = protocol.peak_transmissibility(test_frf.sel(response=common), ident["test"]["band"].values)
    lo, hi = protocol.frf_band(bare_frf)
    bare_peak = protocol.peak_transmissibility(bare_frf.sel(response=common), protocol.mode_bands(bare_hz, lo, hi))
    peak_t[:, 0], peak_t[:, 1] = test_peak[rows, s], model_peak[rows, s]
    tb = bare_peak[rows, s]
    z_eq[:] = (np.asarray(zeta_bare, float) * tb)[:, None] / peak_t
    return xr.Dataset(
        {"damping_ratio": (("mode", "side", "estimator"), zeta, {"units": "1"}),
         "reason": (("mode", "side", "estimator"), reason),
         "identification_spread": (("mode", "side"), spread, {"units": "1"}),
         "identification_spread_relative": (("mode", "side"), rel, {"units": "1"}),
         "spread_reason": (("mode", "side"), spread_why),
         "peak_T": (("mode", "side"), peak_t, {"units": "g/g"}),
         "zeta_peak_equivalent": (("mode", "side"), z_eq, {"units": "1"}),
         "frequency": (("mode", "side"), freq, {"units": "Hz", "long_name": "expected frequency"}),
         "peak_T_bare": ("mode", tb, {"units": "g/g"}),
         "zeta_bare": ("mode", np.asarray(zeta_bare, float), {"units": "1"}),
         "sensor": ("mode", np.asarray([common[k] for k in s], dtype=object))},
        coords={"mode": np.arange(M), "label": ("mode", labels), "side": ["test", "model"],
                "estimator": list(ESTIMATORS)},
        attrs=dict(protocol.PROTOCOL, kind="likeforlike"),
    )
