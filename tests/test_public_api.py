"""The curated public namespaces of hcdamp: every package's ``__all__`` resolves, is documented,
is listed by ``dir()``, and is loaded lazily (importing a package imports no scientific stack).

The namespaces share one PEP 562 helper, :func:`hcdamp.data._lazy.attach`; its behaviour where a
curated name is also a submodule's name (``hcdamp.dem.coupling.simulate``) is checked here too.
"""

import importlib
import importlib.util
import inspect
from pathlib import Path
import re
import subprocess
import sys
import types

import pytest

from hcdamp.data._lazy import attach

#: The packages with a curated namespace.
PACKAGES = ("hcdamp", "hcdamp.data", "hcdamp.ema", "hcdamp.expansion", "hcdamp.dem", "hcdamp.dem.plate",
            "hcdamp.dem.particles", "hcdamp.dem.coupling", "hcdamp.validation")
HEAVY = ("numpy", "scipy", "xarray")


def _run(code):
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return run.stdout.strip().splitlines()[-1]


def _gen_api():
    """``docs/gen_api.py``, the generator of the namespaces page (which finds a constant's defining module)."""
    spec = importlib.util.spec_from_file_location("gen_api", Path(__file__).resolve().parents[1] / "docs" / "gen_api.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _constant_documented(home, name):
    """A ``#:`` doc comment (Sphinx's) on the assignment of `name` in the module that defines it."""
    source = inspect.getsource(importlib.import_module(_gen_api()._defining_module(home, name)))
    return bool(re.search(rf"(?m)^#:.*\n{re.escape(name)}\s*=|^{re.escape(name)}\s*=.*#:", source))


def test_namespaces_page_lists_every_public_name():
    """The docs page (docs/gen_api.py) has one row per name of every package's ``__all__``."""
    text = _gen_api().namespaces_markdown()
    for package in PACKAGES[1:]:  # the root offers its subpackages, each with its own table
        section = text.split(f"### `{package}`\n", 1)[1].split("### ", 1)[0]
        rows = re.findall(r"^\| \{py:\w+\}`(\w+) <", section, flags=re.M)
        assert rows == importlib.import_module(package).__all__, package


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_name_resolves_is_documented_and_listed(package):
    mod = importlib.import_module(package)
    assert mod.__all__, package
    assert len(set(mod.__all__)) == len(mod.__all__)
    listed = dir(mod)
    undocumented = []
    for name in mod.__all__:
        value = getattr(mod, name)
        assert name in listed, f"{package}.{name} not in dir()"
        if isinstance(value, (types.ModuleType, type, types.FunctionType)) or callable(value):
            if not (inspect.getdoc(value) or "").strip():
                undocumented.append(name)
        elif name != "__version__":
            if not _constant_documented(importlib.import_module(f"{package}.{mod._lazy_homes[name]}"), name):
                undocumented.append(name)
    assert not undocumented, f"{package}: no docstring (or #: comment) for {undocumented}"


@pytest.mark.parametrize("package", PACKAGES)
def test_importing_a_package_loads_no_scientific_stack(package):
    loaded = _run(f"import sys, {package}\nprint(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    assert loaded == "[]", f"import {package} loads {loaded}"


def test_a_curated_name_is_kept_when_its_submodule_is_imported_first():
    """``simulate`` is both a function and its module's name: the package gives the function,
    whichever was imported first (as an eager ``from .simulate import simulate`` would)."""
    code = ("import hcdamp.dem.coupling.simulate, hcdamp.dem.coupling.plan\n"
            "from hcdamp.dem.coupling.simulate import run_plan\n"
            "import hcdamp.dem.coupling as c\n"
            "import sys\n"
            "print([callable(c.simulate), callable(c.plan), c.simulate.__module__,\n"
            "       type(sys.modules['hcdamp.dem.coupling.simulate']).__name__, c.run_plan is run_plan])")
    assert _run(code) == "[True, True, 'hcdamp.dem.coupling.simulate', 'module', True]"


def test_attach_on_a_made_up_package(tmp_path, monkeypatch):
    """The helper itself: lazy until used, cached, unknown names an AttributeError, duplicates refused."""
    pkg = tmp_path / "lazypkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from hcdamp.data._lazy import attach\n"
                                     "__getattr__, __dir__, __all__ = attach(__name__, {'impl': ['impl', 'value'],"
                                     " '': ['other']})\n")
    (pkg / "impl.py").write_text('"""impl."""\nvalue = 42\n\ndef impl():\n    """The function."""\n    return 1\n')
    (pkg / "other.py").write_text('"""other."""\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in [m for m in sys.modules if m.startswith("lazypkg")]:
        monkeypatch.delitem(sys.modules, name)
    import lazypkg

    assert lazypkg.__all__ == ["impl", "other", "value"]
    assert "lazypkg.impl" not in sys.modules and set(lazypkg.__all__) <= set(dir(lazypkg))
    assert lazypkg.value == 42 and "lazypkg.impl" in sys.modules
    assert lazypkg.impl() == 1  # the function, though its module has the same name
    assert lazypkg.other.__name__ == "lazypkg.other"
    with pytest.raises(AttributeError, match="no attribute 'missing'"):
        lazypkg.missing
    with pytest.raises(ValueError, match="listed twice"):
        attach("lazypkg", {"a": ["x"], "b": ["x"]})
