"""What goes into a correlation report: its inputs, its sections and its figures.

:class:`ReportInputs` gathers xarray datasets (docs/formats.md) and the
provenance (settings, commands, warnings); :func:`sections` turns them into an ordered
list of :class:`Section` objects - the one description both the HTML and the PDF
writers render, so the two cannot disagree.
"""

from dataclasses import dataclass, field

import io

import numpy as np
import xarray as xr

from hcdamp.data import load_damping_table
from hcdamp.validation.report import figures
from hcdamp.validation.report.tables import mode_table


@dataclass
class ReportInputs:
    """Everything a report shows.

    Attributes
    ----------
    test_frf : xarray.Dataset
        Measured FRFs (frf schema).
    modes : dict of str to xarray.Dataset
        Identified modes per method ("lscf", "half-power", "circle").
    model_frf : xarray.Dataset, optional
        Model FRFs at the same channels (frf schema); attrs ``label`` names the model.
    model_modes : xarray.Dataset, optional
        Model modes (``frequency``, ``damping_ratio``, coord ``label``).
    stabilization : xarray.Dataset, optional
        LSCF poles over ``pole`` (``order``, ``frequency``, ``status``).
    expanded : xarray.Dataset, optional
        Expanded shapes ``shape(mode, dof)`` of the primary method's modes.
    correlation : xarray.Dataset, optional
        ``mac(mode, model_mode)`` and optional ``pair(mode)``.
    damping_by_fill : xarray.DataArray or list of them, optional
        This run's ``damping_ratio(fill_fraction, mode)`` in Table 5's mode numbering
        (and e.g. the model's curve over all fills); given only when the scene is the
        paper's (centre patch), then the Table 5 figure is drawn.
    likeforlike : xarray.Dataset, optional
        Test and model damping through the one identification protocol, per mode, side and
        estimator, with the spread and the peak-equivalent comparison
        (:func:`hcdamp.validation.likeforlike.compare`).
    calibration : xarray.Dataset, optional
        :func:`hcdamp.validation.report.tables.calibration_table`: test, a-priori and
        calibrated damping side by side (``hcdamp report --calibration``).
    timings : xarray.Dataset, optional
        ``cpu_s(method)`` (s) and ``damping_error(method)`` (relative; NaN = no reference).
    sensors : xarray.Dataset, optional
        Sensor layout, drawn on the shape contours.
    plate_size : tuple of float, optional
        (L, W) in m.
    settings : dict
        Processing settings, name -> value (shown first).
    commands : list of str
        Commands that reproduce every number of the report.
    warnings : list of str
        Run-level warnings (shown first).
    title : str
    channels : tuple of str
        Channels of the FRF overlays.
    """

    test_frf: xr.Dataset
    modes: dict
    model_frf: xr.Dataset | None = None
    model_modes: xr.Dataset | None = None
    stabilization: xr.Dataset | None = None
    expanded: xr.Dataset | None = None
    correlation: xr.Dataset | None = None
    damping_by_fill: xr.DataArray | list | None = None
    likeforlike: xr.Dataset | None = None
    timings: xr.Dataset | None = None
    sensors: xr.Dataset | None = None
    plate_size: tuple | None = None
    settings: dict = field(default_factory=dict)
    commands: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    title: str = "hcdamp test-vs-model correlation report"
    channels: tuple = figures.PAPER_CHANNELS
    calibration: xr.Dataset | None = None


@dataclass
class Section:
    """One report section: a heading, an optional caption and either figures or a table."""

    key: str
    heading: str
    caption: str = ""
    figures: list = field(default_factory=list)  # [(caption, matplotlib Figure)]
    table: xr.Dataset | None = None
    images: list = field(default_factory=list)  # [(caption, PNG bytes)], filled by rasterize()


def rasterize(secs, dpi=100):
    """Render every section's figures once to PNG (``Section.images``), the one raster both writers embed.

    Parameters
    ----------
    secs : list of Section
    dpi : int
        Dots per inch of the figures' inch sizes.
    """
    for s in secs:
        s.images = [(caption, figure_png(fig, dpi)) for caption, fig in s.figures]


#: The MAC heat map shows model modes up to this multiple of the highest test frequency ...
MAC_BAND = 1.15
#: ... that are paired or reach this MAC with some test mode.
MAC_SHOW = 0.1


def mac_columns(mac, model_frequency, test_frequency, paired):
    """Positions of the model modes worth a column of the MAC heat map.

    Parameters
    ----------
    mac : numpy.ndarray
        (test, model) MAC.
    model_frequency, test_frequency : numpy.ndarray
        Hz.
    paired : numpy.ndarray
        1-based paired model modes per test mode (0 = none).
    """
    keep = np.zeros(model_frequency.size, bool)
    keep[[p - 1 for p in paired if p > 0]] = True
    top = MAC_BAND * np.max(test_frequency, initial=0.0)
    keep |= (model_frequency <= top) & (np.max(mac, axis=0, initial=0.0) > MAC_SHOW)
    return np.flatnonzero(keep)


def figure_png(fig, dpi=100):
    """Return a matplotlib figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def sections(inputs):
    """Return the report's sections in reading order (settings and warnings first).

    Parameters
    ----------
    inputs : ReportInputs

    Returns
    -------
    list of Section
    """
    table = mode_table(inputs.modes, inputs.model_modes, inputs.correlation, inputs.expanded)
    primary = table.attrs["primary_method"]
    out = [Section("settings", "Processing settings, commands and warnings")]

    present = [c for c in inputs.channels if c in inputs.test_frf["response"].values]
    missing = [c for c in inputs.channels if c not in present]
    frf = Section("frf", "FRF overlays: test vs model",
                  "Log magnitude, phase and coherence of the measured FRF"
                  + (f" beside the model ({inputs.model_frf.attrs.get('label', 'model')})" if inputs.model_frf is not None else "")
                  + (f"; fidelity chosen by the plan: {inputs.model_frf.attrs['plan_reason']}"
                     if inputs.model_frf is not None and inputs.model_frf.attrs.get("plan_reason") else "")
                  + (f". Channels not in the test: {', '.join(missing)}." if missing else "."))
    for c in present:
        frf.figures.append((f"FRF at {c}", figures.frf_overlay(inputs.test_frf, inputs.model_frf, c)))
    out.append(frf)

    if inputs.stabilization is not None:
        out.append(Section("stabilization", "Stabilization diagram",
                           "Poles of the LSCF fit per model order; the automatically selected modes as vertical lines.",
                           [("Stabilization diagram", figures.stabilization_diagram(
                               inputs.stabilization, inputs.test_frf, inputs.modes.get("lscf")))]))

    out.append(Section("modes", "Mode table",
                       f"Rows are the modes of the primary method ({primary}); other methods matched within "
                       f"{100 * table.attrs['match_tolerance']:.0f}% in frequency. Intervals are the methods' own "
                       "confidence intervals. Δf = (test − model)/model of the primary method.",
                       table=table))

    if inputs.calibration is not None:
        out.append(Section("calibration", "Damping: test, a-priori model and calibrated model",
                           inputs.calibration.attrs["calibrated_on"], table=inputs.calibration))

    if inputs.correlation is not None and inputs.model_modes is not None:
        mm = inputs.model_modes
        cols = mac_columns(inputs.correlation["mac"].values, mm["frequency"].values,
                           inputs.modes[primary]["frequency"].values, table["model_mode"].values)
        mac = inputs.correlation["mac"].isel({inputs.correlation["mac"].dims[1]: cols})
        shown = ("" if cols.size == mm.sizes["mode"] else
                 f" Shown: the {cols.size} of {mm.sizes['mode']} model modes up to {MAC_BAND:g}x the highest test "
                 f"frequency, paired or with MAC > {MAC_SHOW:g}.")
        out.append(Section("mac", "MAC matrix", "Modal assurance criterion between the test shapes and the model shapes "
                           "at the sensors." + shown,
                           [("MAC", figures.mac_heatmap(
                               mac, inputs.modes[primary]["frequency"].values, mm["frequency"].values[cols],
                               mm["label"].values[cols] if "label" in mm.coords else None))]))

    if inputs.expanded is not None:
        out.append(Section("shapes", "Expanded mode shapes",
                           "Out-of-plane component of the test shapes expanded onto the plate model, normalised to the largest "
                           "displacement; dots are the sensors, the black line the nodal line.",
                           [("Expanded shapes", figures.mode_shape_contours(
                               inputs.expanded, inputs.sensors, plate_size=inputs.plate_size))]))

    if inputs.likeforlike is not None:
        out.append(Section("likeforlike", "Damping like for like: test and model through one protocol",
                           "The test's and the model's FRFs through the same identification (one band per mode, "
                           "half-power, circle fit and LSCF in it, the pole nearest the expected frequency; "
                           "docs/theory.md). The spread (max - min of the three) is the identification uncertainty "
                           "of the mode; 'linearised' is the model's own eigenvalue. Beside them, estimator-free: "
                           "the peak transmissibility T at the model's strongest sensor and the peak-equivalent "
                           "damping zeta_bare * T_bare / T, for test and model alike.",
                           table=inputs.likeforlike))

    if inputs.damping_by_fill is not None:
        t5 = load_damping_table()
        out.append(Section("table5", "Damping vs fill fraction against the paper's Table 5",
                           t5.attrs["source"] + "; this run's identified damping as stars.",
                           [("Damping vs fill", figures.damping_vs_fill(t5, inputs.damping_by_fill))]))

    if inputs.timings is not None:
        out.append(Section("speed", "Speed vs accuracy",
                           "CPU time of each method of this run against its mean relative damping error over the reference "
                           "modes in the band, a missed mode counting as 100% (hollow markers: no reference). Dotted: "
                           "Pareto front.",
                           [("Speed vs accuracy", figures.speed_accuracy(inputs.timings))]))
    return out
