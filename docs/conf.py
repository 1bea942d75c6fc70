"""Sphinx configuration of the hcdamp documentation.

Build from the repository root (after ``pip install -e ".[docs]"``)::

    python -m sphinx -W -b html docs docs/_build/html
"""

import sys
import types
from pathlib import Path

from sphinx.ext import autosummary as _autosummary

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gen_api  # noqa: E402  (docs/gen_api.py, beside this file)
import gen_cli  # noqa: E402  (docs/gen_cli.py, beside this file)

gen_cli.write(Path(__file__).resolve().parent / "_generated" / "cli.md")  # the CLI reference page
gen_api.write(Path(__file__).resolve().parent / "_generated" / "namespaces.md")  # the public namespaces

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



def _module_first(name, *args, **kwargs):
    """autosummary's name lookup, preferring a module where a package attribute has its name.

    autosummary resolves ``hcdamp.dem.coupling.simulate`` as the attribute ``simulate`` of
    ``hcdamp.dem.coupling`` first: the function of the curated namespace, whose module (same
    name) would then get no page of its own.  The pages here are the modules' (their objects are
    documented where they are defined), so the module wins.
    """
    obj, parent, modname = _lookup(name, *args, **kwargs)
    if not isinstance(obj, types.ModuleType) and isinstance(sys.modules.get(name), types.ModuleType):
        return sys.modules[name], None, name
    return obj, parent, modname


_lookup = _autosummary._import_by_name
_autosummary._import_by_name = _module_first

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
