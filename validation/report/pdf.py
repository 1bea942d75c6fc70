"""PDF rendering of the report with matplotlib's PdfPages (no browser needed).

Pages: the settings/commands/warnings text (as many pages as it needs), then per
section its table (landscape, split over pages) and its figures, one per page, in
the HTML's order.  Figures are the same PNGs the HTML embeds (drawn once: drawing a
figure costs far more than placing its raster on a page).
"""

import io
import textwrap

import matplotlib.image
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from hcdamp.validation.report.tables import format_table

#: A4 landscape, inches.
PAGE = (11.69, 8.27)
LINES_PER_PAGE = 46
ROWS_PER_PAGE = 18


def _text_pages(inputs):
    lines = [inputs.title, ""]
    lines += ["WARNINGS"] + ([f"  ! {w}" for w in inputs.warnings] or ["  none"]) + [""]
    lines += ["SETTINGS"] + [f"  {k}: {v}" for k, v in inputs.settings.items()] + [""]
    lines += ["COMMANDS (reproduce every number of this report)"] + [f"  {c}" for c in inputs.commands]
    wrapped = []
    for ln in lines:
        wrapped += textwrap.wrap(ln, 130, subsequent_indent="      ") or [""]
    pages = []
    for start in range(0, len(wrapped), LINES_PER_PAGE):
        fig = Figure(figsize=PAGE)
        fig.text(0.04, 0.96, "\n".join(wrapped[start:start + LINES_PER_PAGE]), va="top", ha="left",
                 family="monospace", fontsize=8.5)
        pages.append(fig)
    return pages


def _table_pages(section):
    headers, rows = format_table(section.table)
    pages = []
    for start in range(0, max(len(rows), 1), ROWS_PER_PAGE):
        chunk = [[textwrap.shorten(t, 60) if j == len(headers) - 1 else t for j, (t, _) in enumerate(r)]
                 for r in rows[start:start + ROWS_PER_PAGE]]
        fig = Figure(figsize=PAGE)
        ax = fig.add_axes([0.02, 0.05, 0.96, 0.85])
        ax.axis("off")
        fig.text(0.02, 0.95, section.heading, fontsize=13, weight="bold")
        fig.text(0.02, 0.92, textwrap.fill(section.caption, 190), fontsize=7.5, va="top")
        if chunk:
            tab = ax.table(cellText=chunk, colLabels=headers, loc="upper center", cellLoc="right")
            tab.auto_set_font_size(False)
            tab.set_fontsize(6.5)
            tab.auto_set_column_width(list(range(len(headers))))
        else:
            ax.text(0.5, 0.5, "no modes identified", ha="center")
        pages.append(fig)
    return pages


def _image_page(heading, caption, png):
    fig = Figure(figsize=PAGE)
    fig.text(0.02, 0.96, f"{heading}: {caption}", fontsize=11, weight="bold")
    ax = fig.add_axes([0.02, 0.02, 0.96, 0.9])
    ax.imshow(matplotlib.image.imread(io.BytesIO(png), format="png"), interpolation="antialiased")
    ax.axis("off")
    return fig


def write_pdf(inputs, sections, path):
    """Write the report as a PDF.

    Parameters
    ----------
    inputs : validation.report.content.ReportInputs
    sections : list of validation.report.content.Section
        Rasterized (:func:`hcdamp.validation.report.content.rasterize`).
    path : pathlib.Path
        Destination (write through :func:`hcdamp.data.atomic.atomic_path`).

    Returns
    -------
    int
        Number of pages written.
    """
    pages = _text_pages(inputs)
    for s in sections:
        if s.table is not None:
            pages += _table_pages(s)
        pages += [_image_page(s.heading, caption, png) for caption, png in s.images]
    with PdfPages(path, metadata={"Title": inputs.title, "Creator": "hcdamp"}) as pdf:
        for fig in pages:
            pdf.savefig(fig)
    return len(pages)
