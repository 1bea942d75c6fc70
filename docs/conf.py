"""Sphinx configuration of the hcdamp documentation.

Build from the repository root (after ``pip install -e ".[docs]"``)::

    python -m sphinx -W -b html docs docs/_build/html
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gen_cli  # noqa: E402  (docs/gen_cli.py, beside this file)

gen_cli.write(Path(__file__).resolve().parent / "_generated" / "cli.md")  # the CLI reference page

project = "hcdamp"
author = "hcdamp developers"
copyright = "2026, hcdamp developers"
try:
    from importlib.metadata import version as _version

    release = _version("hcdamp")
except Exception:  # not installed: the docs still build from the source tree
    release = "0.1.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "_generated", "examples/*.py"]
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

autosummary_generate = True
autosummary_imported_members = False
# Each object is documented once, in the module that defines it (packages re-export names in
# their __all__; documenting them twice makes every cross-reference ambiguous).
autodoc_default_options = {"members": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
napoleon_use_ivar = True  # dataclass "Attributes" as fields, not a second description of each attribute

# Docstrings use |x| for absolute values and other plain-text mathematics that reStructuredText
# reads as markup; the text still renders, so these do not fail the -W build.
suppress_warnings = ["docutils"]

html_theme = "alabaster"
html_title = f"hcdamp {release}"
