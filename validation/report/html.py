"""Self-contained HTML rendering of the report: figures inlined as base64 PNG, no remote resources.

The page needs no network and no files beside it: styles and the table-sorting
script are inline, every figure is a ``data:image/png;base64`` URI.
"""

import base64
import datetime as _dt
from importlib import metadata, resources

import jinja2

from hcdamp.validation.report.tables import format_table

def png_data_uri(png):
    """Return PNG bytes as a ``data:`` URI."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _version():
    try:
        return metadata.version("hcdamp")
    except metadata.PackageNotFoundError:
        return "unknown"


def render_html(inputs, sections):
    """Return the report page as a string.

    Parameters
    ----------
    inputs : validation.report.content.ReportInputs
        For the title, settings, commands and warnings.
    sections : list of validation.report.content.Section
        What :func:`hcdamp.validation.report.content.sections` returned, rasterized
        (:func:`hcdamp.validation.report.content.rasterize`).

    Returns
    -------
    str
        One self-contained HTML document.
    """
    env = jinja2.Environment(
        loader=jinja2.FunctionLoader(
            lambda name: resources.files("hcdamp.validation.report").joinpath("templates", name).read_text()
        ),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
    )
    rendered = []
    n_fig = 1
    for s in sections:
        headers, rows = format_table(s.table) if s.table is not None else ([], [])
        images = [(caption, png_data_uri(png)) for caption, png in s.images]
        rendered.append(dict(key=s.key, heading=s.heading, caption=s.caption, table=s.table,
                             headers=headers, rows=rows, images=images, first_figure=n_fig))
        n_fig += len(images)
    return env.get_template("report.html.j2").render(
        title=inputs.title,
        version=_version(),
        generated=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        sections=rendered,
        settings=[(str(k), str(v)) for k, v in inputs.settings.items()],
        commands=list(inputs.commands),
        warnings=list(inputs.warnings),
    )
