"""Measured damping from a test's FRFs, identified exactly as the forward model reads the model.

A row of the measured-damping file may name the configuration's measured FRFs
(``frf = "fill75.uff"``) instead of listing damping ratios.  They are identified with the
one identification protocol (:mod:`hcdamp.ema.protocol`) at the model's own resonances of
that configuration - the expected modes ``hcdamp simulate`` uses too - so the test and the
virtual test are read with the same bands, pole selection and estimator:

* the calibration's estimator gives the measured value: ``half-power`` (the protocol's
  half-power identification) or ``half-power-peak`` (the -3 dB width of the highest
  transmissibility peak); ``linearised`` has no measured counterpart and is refused;
* the measured value's identification uncertainty is half the log range of the protocol's
  half-power, circle-fit and LSCF values on the same FRF; it is added in quadrature to the
  model's (:mod:`hcdamp.validation.calibration.posterior` takes the sum);
* a mode the estimator cannot identify, or whose value the protocol warns about as one
  resonance split in two (:func:`hcdamp.ema.protocol.at_risk`), is no number: it is left
  out and listed in ``skipped``.
"""

import numpy as np

from hcdamp.data.errors import InputError

#: The protocol's methods whose spread is a measured value's identification uncertainty.
SPREAD_METHODS = ("half-power", "circle", "lscf")


def read_frf(path):
    """The FRF dataset of `path` (``.uff``/``.unv``: dataset 58; else the NetCDF FRF schema)."""
    from pathlib import Path

    from hcdamp.data.errors import about

    with about(path):
        if Path(path).suffix.lower() in (".uff", ".unv"):
            from hcdamp.ema.uff import read_frf_uff

            return read_frf_uff(path)
        from hcdamp.ema.netcdf import read_frf as read_nc

        return read_nc(path)


def identify(frf, labels, expected_hz, estimator):
    """Damping of the expected modes of one measured FRF, by `estimator`, with its uncertainty.

    Parameters
    ----------
    frf : xarray.Dataset
        FRF schema.
    labels : list of str
    expected_hz : array_like
        The model's resonances of these modes, Hz.
    estimator : {"half-power", "half-power-peak"}

    Returns
    -------
    zeta : numpy.ndarray
        Damping ratios (NaN: no number).
    sd : numpy.ndarray
        Identification s.d. in natural-log units (0 where fewer than two methods gave a number).
    reasons : list of str
        "" or why there is no number.
    """
    import warnings

    from hcdamp.ema.protocol import (at_risk, frf_band, half_power_peak, identify_expected, mode_bands,
                                     peak_transmissibility)
    from hcdamp.validation.calibration.forward import half_log_range

    if estimator not in ("half-power", "half-power-peak"):
        raise InputError(f"the {estimator} estimator has no measured counterpart: calibrate on FRFs with "
                         f"half-power or half-power-peak")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ident = identify_expected(frf, expected_hz, labels, methods=SPREAD_METHODS)
    z = {m: np.asarray(ident["damping_ratio"].sel(estimator=m).values, float) for m in SPREAD_METHODS}
    warned = [at_risk(w) for w in ident["warning"].sel(estimator="half-power").values]
    reasons = [str(r) for r in ident["reason"].sel(estimator="half-power").values]
    if estimator == "half-power":
        zeta = np.where(warned, np.nan, z["half-power"])
        reasons = [r or ("one resonance split in two (protocol warning)" if w else "") for r, w in zip(reasons, warned)]
    else:
        bands = mode_bands(np.asarray(expected_hz, float), *frf_band(frf))
        sensor = np.nanargmax(peak_transmissibility(frf, bands), axis=1)
        zeta, reasons = half_power_peak(frf, bands, sensor)
        zeta = np.asarray(zeta, float)
        reasons = [str(r) for r in reasons]
    logs = np.log(np.stack([z[m] for m in SPREAD_METHODS]))
    sd = np.where(np.isfinite(logs).sum(axis=0) >= 2, half_log_range(logs), 0.0)
    reasons = [r if (r or np.isfinite(v)) else "no number" for r, v in zip(reasons, zeta)]
    return zeta, sd, reasons


def identify_rows(test, rig_labels, rig_frequencies, estimator):
    """`test` with every FRF row's ``measured`` (and ``measured_sd``) identified; failures skipped.

    Parameters
    ----------
    test : dict
        :func:`hcdamp.validation.calibration.calfile.read_test` output.
    rig_labels, rig_frequencies : list
        Per configuration, the model's excited-mode labels and resonances (Hz) at neutral
        parameters.
    estimator : str
        The calibration's estimator.

    Returns
    -------
    dict
        A new test dict (the input is not changed), configurations in the same order; a row
        with no mode identified has an empty ``measured``.
    """
    configs, skipped = [], list(test["skipped"])
    for ci, c in enumerate(test["configurations"]):
        if c.get("frf") is None:
            configs.append(c)
            continue
        labels = [m for m in test["modes"] if m in rig_labels[ci]]
        if not labels:
            raise InputError(f"{c['frf']}: none of the modes {', '.join(test['modes'])} is an excited mode of the "
                             f"scene at fill {c['fill']:g}")
        hz = [float(rig_frequencies[ci][rig_labels[ci].index(m)]) for m in labels]
        zeta, sd, reasons = identify(read_frf(c["frf"]), labels, hz, estimator)
        measured = {m: float(v) for m, v in zip(labels, zeta) if np.isfinite(v)}
        skipped += [f"fill {c['fill']:g} {m} ({c['frf']}): {r}" for m, v, r in zip(labels, zeta, reasons)
                    if not np.isfinite(v)]
        configs.append(dict(c, measured=measured,
                            measured_sd={m: float(s) for m, v, s in zip(labels, zeta, sd) if np.isfinite(v)}))
    return dict(test, configurations=configs, skipped=skipped)
