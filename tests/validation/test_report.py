"""The correlation report: its mode table, figures, self-containment, PDF and browser rendering."""

import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.validation.report import write_report
from hcdamp.validation.report.browser import check_images, check_in_browser, chromium_path
from hcdamp.validation.report.figures import pareto_front, pole_status, _phase_deg
from hcdamp.validation.report.tables import mode_table

PAPER_LABELS = ["(1,1)", "(3,1)", "(1,3)", "(3,3)"]


@pytest.fixture(scope="module")
def written(report_inputs, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return write_report(report_inputs, out)


class _Tables(HTMLParser):
    """Collect the text of every <td> of every table row."""

    def __init__(self):
        super().__init__()
        self.rows, self._row, self._cell = [], None, None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def test_mode_table_pairs_test_modes_with_model_by_mac(report_inputs):
    table = mode_table(report_inputs.modes, report_inputs.model_modes, report_inputs.correlation,
                       report_inputs.expanded)
    assert table.attrs["primary_method"] == "lscf"
    assert list(table["model_label"].values) == PAPER_LABELS
    # Shapes are sin-like vs a 14x13 MITC4 plate: paired MACs are high (>0.9), not exact.
    assert np.all(table["mac"].values > 0.9)
    f_test = report_inputs.modes["lscf"]["frequency"].values
    f_model = report_inputs.model_modes["frequency"].values[table["model_mode"].values - 1]
    np.testing.assert_allclose(table["delta_f_percent"].values, 100 * (f_test - f_model) / f_model, rtol=1e-12)
    # The circle fit gave only three modes: the fourth row is empty for it, not mismatched.
    circle = table["frequency"].sel({"method": "circle"}).values
    assert np.isnan(circle[3]) and np.all(np.isfinite(circle[:3]))
    np.testing.assert_allclose(table["damping_ratio"].sel({"method": "half-power"}).values,
                               report_inputs.modes["half-power"]["damping_ratio"].values)
    assert "gap to pinned mode" in table["warning"].values[1]
    assert list(table["method_used"].values) == ["ems", "ems", "serep", "ems"]


def test_mode_table_without_shapes_pairs_by_frequency_and_says_so(report_inputs):
    table = mode_table(report_inputs.modes, report_inputs.model_modes)
    assert np.all(np.isnan(table["mac"].values))
    assert all("paired by frequency" in w for w in table["warning"].values)
    # Nearest in frequency is not the right shape for the (3,3) test mode at 884.5 Hz on this
    # coarse model: (4,1) at ~949 Hz lies nearer than (3,3) at ~955 Hz - why MAC pairing matters.
    assert table["model_label"].values[3] == "(4,1)"


def test_mode_table_flags_poor_mac(report_inputs):
    corr = report_inputs.correlation.copy()
    corr["mac"] = corr["mac"] * 0.5
    table = mode_table(report_inputs.modes, report_inputs.model_modes, corr)
    assert all("MAC" in w for w in table["warning"].values)


def test_mode_table_rejects_bad_input(report_inputs):
    with pytest.raises(InputError, match="at least one method"):
        mode_table({})
    bad = xr.Dataset({"mac": (("mode", "model_mode"), np.ones((3, 10)))})
    with pytest.raises(InputError, match="expected \\(4, 10\\)"):
        mode_table(report_inputs.modes, report_inputs.model_modes, bad)
    with pytest.raises(InputError, match="primary method"):
        mode_table(report_inputs.modes, primary="polymax")


def test_report_table_and_json_hold_the_modes(written, report_inputs):
    html = written["html"].read_text()
    parser = _Tables()
    parser.feed(html)
    mode_rows = [r for r in parser.rows if len(r) > 10 and r[0].isdigit()]
    assert len(mode_rows) == 4
    for row, label, f in zip(mode_rows, PAPER_LABELS, report_inputs.modes["lscf"]["frequency"].values):
        assert label in " ".join(row)
        assert row[1].startswith(f"{f:.1f}")
    doc = json.loads(written["json"].read_text())
    assert [m["model_label"] for m in doc["modes"]] == PAPER_LABELS
    assert doc["commands"] == report_inputs.commands
    np.testing.assert_allclose([m["methods"]["lscf"]["damping_ratio"] for m in doc["modes"]],
                               report_inputs.modes["lscf"]["damping_ratio"].values)


def test_report_is_self_contained_and_its_figures_decode(written):
    html = written["html"].read_text()
    assert not re.search(r"(?:src|href)\s*=\s*[\"']?\s*(?:https?:)?//", html, re.I)
    assert not re.search(r"url\(\s*['\"]?(?:https?:)?//", html, re.I)
    assert "<link" not in html.lower()
    n, problems = check_images(html)
    # 4 FRF overlays + stabilization + MAC + shapes + Table 5 + speed/accuracy
    assert n == written["figures"] == 9
    assert problems == []
    # Settings and warnings come first.
    assert html.index("Processing settings") < html.index("FRF overlays") < html.index("Mode table")


def test_image_check_catches_a_broken_image(written):
    html = written["html"].read_text()
    broken = html.replace("data:image/png;base64,iVBOR", "data:image/png;base64,AAAAA", 1)
    n, problems = check_images(broken)
    assert n == 9 and len(problems) == 1


def test_pdf_has_one_page_per_figure_plus_text_and_table(written):
    data = written["pdf"].read_bytes()
    assert data.startswith(b"%PDF")
    pages = len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", data))
    assert pages == written["pdf_pages"] == 1 + 1 + 9  # settings text + mode table + figures


@pytest.mark.skipif(chromium_path() is None, reason="Chromium not installed (apt-get install chromium)")
def test_report_renders_in_chromium_with_all_images(written, tmp_path):
    shot = tmp_path / "report.png"
    seen = check_in_browser(written["html"], screenshot=shot, window=(1280, 3000))
    assert seen == {"images": 9, "broken": 0}
    from PIL import Image

    im = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert im.shape == (3000, 1280) and im.std() > 10  # not a blank page


@pytest.mark.skipif(chromium_path() is None, reason="Chromium not installed (apt-get install chromium)")
def test_chromium_probe_counts_a_broken_image(written, tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text(written["html"].read_text().replace("data:image/png;base64,iVBOR", "data:image/png;base64,AAAAA", 1))
    assert check_in_browser(bad) == {"images": 9, "broken": 1}


def test_pareto_front_and_pole_status_known_answers():
    cost = np.array([1.0, 2.0, 0.5, 3.0, 1.5])
    err = np.array([5.0, 1.0, 6.0, 0.5, 5.5])
    assert sorted(pareto_front(cost, err)) == [0, 1, 2, 3]  # 4 is dominated by 0
    assert pareto_front(np.array([1.0, 2.0]), np.array([np.nan, 1.0])).tolist() == [1]
    stab = xr.Dataset({"stable_frequency": ("pole", [True, True, True, False]),
                       "stable_damping": ("pole", [True, True, False, False]),
                       "stable": ("pole", [True, False, False, False])})
    assert list(pole_status(stab)) == ["stable", "fd", "f", "new"]


def test_phase_is_broken_at_wraps():
    h = np.exp(1j * np.radians([170.0, 179.0, -179.0, -170.0]))
    ph, at = _phase_deg(h)
    assert at.tolist() == [2] and np.isnan(ph[2]) and ph.size == 5


def test_mac_columns_keep_paired_and_correlated_modes_in_band():
    from hcdamp.validation.report.content import mac_columns

    mac = np.array([[0.95, 0.02, 0.30, 0.9], [0.01, 0.05, 0.02, 0.0]])
    model_f = np.array([160.0, 320.0, 540.0, 2000.0])
    test_f = np.array([162.0, 600.0])
    # paired 1 and 2; model 3 correlates (0.30) in band; model 4 correlates but lies above 1.15 x 600 Hz
    assert mac_columns(mac, model_f, test_f, np.array([1, 2])).tolist() == [0, 1, 2]


def test_mode_table_shows_a_failed_estimate_as_failed_with_its_reason(report_inputs):
    """A method's mode whose damping ratio could not be estimated (NaN, reason) is no number in the table."""
    from hcdamp.validation.report import table_json
    from hcdamp.validation.report.tables import format_table

    modes = dict(report_inputs.modes)
    hp = modes["half-power"].copy(deep=True)
    hp["damping_ratio"].values[0] = np.nan
    hp["damping_ratio_ci"].values[0] = np.nan
    hp["warning"].values[0] = "failed: a -3 dB point lies outside the band"
    modes["half-power"] = hp
    table = mode_table(modes, report_inputs.model_modes)
    headers, rows = format_table(table)
    col = headers.index("ζ half-power (%)")
    assert rows[0][col][0] == "failed (see warnings)" and "-3 dB point" in rows[0][-1][0]
    assert rows[1][col][0][0].isdigit()
    assert table_json(table)[0]["methods"]["half-power"]["damping_ratio"] is None
