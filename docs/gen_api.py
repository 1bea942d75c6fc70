"""Write the page of hcdamp's public namespaces from each package's ``__all__``.

Run by ``docs/conf.py`` at every documentation build, so the lists are generated from the code
(:func:`hcdamp.data._lazy.attach`) and never copied by hand; it can also be run alone::

    python docs/gen_api.py docs/_generated/namespaces.md

Each name links to where it is documented, its defining module (the API reference documents every
object once, there); the table gives the first line of its docstring.
"""

import importlib
import inspect
import re
import sys
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The packages with a curated namespace, in the order of the page.
PACKAGES = ("hcdamp.data", "hcdamp.ema", "hcdamp.expansion", "hcdamp.dem", "hcdamp.dem.plate",
            "hcdamp.dem.particles", "hcdamp.dem.coupling", "hcdamp.validation")


def _target(package, name, value):
    """(role, dotted target) of `name` of `package`, where autodoc documents it."""
    if isinstance(value, types.ModuleType):
        return "mod", value.__name__
    if inspect.isclass(value):
        return "class", f"{value.__module__}.{value.__qualname__}"
    if inspect.isfunction(value):
        return "func", f"{value.__module__}.{value.__qualname__}"
    home = importlib.import_module(f"{package}.{importlib.import_module(package)._lazy_homes[name]}")
    return "data", f"{_defining_module(home, name)}.{name}"


def _defining_module(module, name):
    """The module that assigns `name` (``NAME = ...``), following ``from X import NAME`` re-exports."""
    for _ in range(4):
        source = inspect.getsource(module)
        if re.search(rf"(?m)^{re.escape(name)}\s*=", source):
            return module.__name__
        origin = re.search(rf"(?m)^from (\S+) import [^\n]*\b{re.escape(name)}\b", source)
        if origin is None:
            break
        module = importlib.import_module(origin.group(1))
    return module.__name__


def _summary(value):
    if isinstance(value, (types.ModuleType, type, types.FunctionType)):
        doc = inspect.getdoc(value) or ""
        first = doc.strip().split("\n\n")[0].replace("\n", " ").replace("|", "\\|")
        return re.sub(r":[a-z]+:`~?([^`]+)`", r"`\1`", first)  # reST roles as code in the Markdown table
    return f"constant: `{value!r}`" if len(repr(value)) < 60 else "constant"


def namespaces_markdown():
    """The page as Markdown text: one table per package, a row per name of its ``__all__``."""
    lines = []
    for package in PACKAGES:
        mod = importlib.import_module(package)
        lines += [f"### `{package}`", "", "| name | what |", "| --- | --- |"]
        for name in mod.__all__:
            value = getattr(mod, name)
            role, target = _target(package, name, value)
            lines.append(f"| {{py:{role}}}`{name} <{target}>` | {_summary(value)} |")
        lines.append("")
    return "\n".join(lines)


def write(path):
    """Write the namespaces page to `path` (when it changed)."""
    from gen_cli import write_if_changed  # docs/gen_cli.py, beside this file (on sys.path: conf.py, or run here)

    return write_if_changed(path, namespaces_markdown())


if __name__ == "__main__":
    print(write(sys.argv[1] if len(sys.argv) > 1 else ROOT / "docs" / "_generated" / "namespaces.md"))
