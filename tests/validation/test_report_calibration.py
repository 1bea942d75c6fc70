"""The report's calibration table: test, a-priori and calibrated damping side by side, and on what."""

from dataclasses import replace

import numpy as np

from hcdamp.validation.report import write_report
from hcdamp.validation.report.tables import calibration_table, format_table, mode_table


def _cal():
    return {"parameters": [{"name": "acting_mass_fraction", "median": 0.18, "interval_90": [0.07, 0.32]}],
            "calibrated_on": {"source": "data/paper/table5_damping.toml", "n_values": 12, "fills": [0.5, 0.75, 0.861],
                              "amplitudes_g": [0.5], "frequency_hz": [166.0, 906.0]},
            "forward_model": {"estimator": "half-power-peak"}}


def test_calibration_table_sits_beside_the_test_and_the_a_priori_model(report_inputs, tmp_path):
    table = mode_table(report_inputs.modes, report_inputs.model_modes, report_inputs.correlation)
    labels = [str(v) for v in table["model_label"].values if str(v)]
    predicted = {lab: {"damping_ratio": 0.02 + 0.001 * k, "damping_ratio_interval": [0.01, 0.04],
                       "damping_ratio_a_priori": 0.05 + 0.001 * k} for k, lab in enumerate(labels)}
    predicted["(9,9)"] = {"damping_ratio": None, "damping_ratio_interval": None}  # a mode the test lacks
    ct = calibration_table(table, predicted, _cal())
    primary = table.attrs["primary_method"]
    i = [str(v) for v in table["model_label"].values].index(labels[0])
    assert ct["test"].values[0] == table["damping_ratio"].sel({"method": primary}).values[i]
    # a-priori by the calibration's own estimator (the forward model at neutral parameters), not
    # the report's model column, which another estimator may have produced
    assert ct["a_priori"].values[0] == predicted[ct["label"].values[0]]["damping_ratio_a_priori"]
    assert np.isnan(ct["test"].values[-1]) and np.isnan(ct["calibrated"].values[-1])
    headers, rows = format_table(ct)
    assert headers[3].startswith("ζ calibrated") and rows[0][3][0] == "2.00 [1.00, 4.00]"
    assert "acting_mass_fraction = 0.18 [0.07, 0.32]" in ct.attrs["calibrated_on"]
    assert "Held-out error" not in ct.attrs["calibrated_on"]  # an old CAL.json has no nested CV
    nested = dict(_cal(), selection_cv={"mean_abs_error": 0.142, "worst_fold_mean_abs_error": 0.155,
                                        "coverage_90": 0.917})
    assert ("Held-out error of the whole procedure (each configuration left out, the parameters chosen and fitted "
            "without it): mean 14.2%, worst configuration 15.5%, 90% intervals covering 92%."
            in calibration_table(table, predicted, nested).attrs["calibrated_on"])
    res = write_report(replace(report_inputs, calibration=ct), tmp_path / "rep")
    html = open(res["html"], encoding="utf-8").read()
    assert "calibrated model" in html and "2.00 [1.00, 4.00]" in html and "table5_damping.toml" in html
