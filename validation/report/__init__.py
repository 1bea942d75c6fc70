"""The test-vs-model correlation report (self-contained HTML and PDF).

Build a :class:`ReportInputs` from xarray datasets and call :func:`write_report`::

    from hcdamp.validation.report import ReportInputs, write_report
    paths = write_report(ReportInputs(test_frf=frf, modes={"lscf": modes}), "report/")

The HTML embeds every figure as a base64 PNG and needs no network; the PDF has the
same sections.  ``report.json`` beside them holds the mode table's numbers.
"""

from pathlib import Path

import numpy as np

from hcdamp.data.atomic import atomic_path
from hcdamp.data.jsonio import dumps as _json_dumps
from hcdamp.validation.report.content import ReportInputs, Section, rasterize, sections
from hcdamp.validation.report.html import render_html
from hcdamp.validation.report.pdf import write_pdf

#: Reports are documents to share: rw-r--r-- (the atomic temporary file is created 0600).
READABLE = 0o644

__all__ = ["ReportInputs", "Section", "sections", "write_report", "table_json", "likeforlike_json"]


def _num(v):
    v = float(v)
    return v if np.isfinite(v) else None


def table_json(table):
    """Return the mode table as JSON-ready rows (damping as ratios, NaN as null)."""
    rows = []
    for i in range(table.sizes["row"]):
        r = table.isel(row=i)
        rows.append({
            "row": int(r["row"]),
            "methods": {
                str(m): {
                    "frequency_hz": _num(r["frequency"].sel({"method": m})),
                    "frequency_ci_hz": [_num(v) for v in r["frequency_ci"].sel({"method": m}).values],
                    "damping_ratio": _num(r["damping_ratio"].sel({"method": m})),
                    "damping_ratio_ci": [_num(v) for v in r["damping_ratio_ci"].sel({"method": m}).values],
                }
                for m in table["method"].values
            },
            "model_mode": int(r["model_mode"]),
            "model_label": str(r["model_label"].item()),
            "model_frequency_hz": _num(r["model_frequency"]),
            "model_damping_ratio": _num(r["model_damping_ratio"]),
            "delta_f_percent": _num(r["delta_f_percent"]),
            "mac": _num(r["mac"]),
            "method_used": str(r["method_used"].item()),
            "warning": str(r["warning"].item()),
        })
    return rows


def likeforlike_json(ds):
    """The like-for-like comparison as JSON-ready rows (NaN as null; reasons of failed estimates)."""
    rows = []
    for k in range(ds.sizes["mode"]):
        r = ds.isel(mode=k)
        row = {"label": str(r["label"].item()), "sensor": str(r["sensor"].item()),
               "peak_transmissibility_bare": _num(r["peak_T_bare"]), "damping_ratio_bare": _num(r["zeta_bare"])}
        for side in ("test", "model"):
            est = [str(e) for e in ds["estimator"].values if not (side == "test" and str(e) == "linearised")]
            rs = r.sel(side=side)
            row[side] = {
                "frequency_hz": _num(rs["frequency"]),
                "damping_by_estimator": {e: _num(rs["damping_ratio"].sel(estimator=e)) for e in est},
                "damping_by_estimator_reason": {e: str(rs["reason"].sel(estimator=e).item()) for e in est
                                                if not np.isfinite(float(rs["damping_ratio"].sel(estimator=e)))},
                "identification_spread": _num(rs["identification_spread"]),
                "identification_spread_relative": _num(rs["identification_spread_relative"]),
                **({"identification_spread_reason": str(rs["spread_reason"].item())}
                   if "spread_reason" in rs and not np.isfinite(float(rs["identification_spread"])) else {}),
                "peak_transmissibility": _num(rs["peak_T"]),
                "zeta_peak_equivalent": _num(rs["zeta_peak_equivalent"]),
            }
        rows.append(row)
    return rows


def write_report(inputs, out_dir):
    """Write ``report.html``, ``report.pdf`` and ``report.json`` into `out_dir`.

    Parameters
    ----------
    inputs : ReportInputs
    out_dir : str or os.PathLike
        Created if missing.

    Returns
    -------
    dict
        ``html``, ``pdf``, ``json`` (paths), ``pdf_pages`` (int), ``figures`` (int)
        and ``table`` (the mode table Dataset).
    """
    out = Path(out_dir)
    secs = sections(inputs)
    rasterize(secs)
    table = next(s.table for s in secs if s.table is not None)
    page = render_html(inputs, secs)
    paths = {k: out / f"report.{k}" for k in ("html", "pdf", "json")}
    with atomic_path(paths["html"]) as tmp:
        tmp.write_text(page, encoding="utf-8")
        tmp.chmod(READABLE)
    with atomic_path(paths["pdf"]) as tmp:
        n_pages = write_pdf(inputs, secs, tmp)
        tmp.chmod(READABLE)
    doc = {"title": inputs.title, "settings": {str(k): str(v) for k, v in inputs.settings.items()},
           "commands": list(inputs.commands), "warnings": list(inputs.warnings),
           "primary_method": table.attrs["primary_method"], "modes": table_json(table)}
    if inputs.likeforlike is not None:
        doc["likeforlike"] = likeforlike_json(inputs.likeforlike)
    with atomic_path(paths["json"]) as tmp:
        tmp.write_text(_json_dumps(doc, indent=1), encoding="utf-8")
        tmp.chmod(READABLE)
    return dict(paths, pdf_pages=n_pages, figures=sum(len(s.figures) for s in secs), table=table)
