"""One curated namespace per package, loaded on first use (PEP 562): the one helper every
``__init__.py`` of hcdamp uses.

A package lists where each public name lives; :func:`attach` returns the package's
``__getattr__``, ``__dir__`` and ``__all__``.  Nothing is imported until a name is first
used (``hcdamp --help`` must not pay for numpy, scipy or xarray), then the name is cached
on the package.

Written here rather than taken from ``lazy_loader`` (scientific-python): that package is
not among hcdamp's dependencies, and its ``attach`` does not keep a curated name that is
also a submodule's name (``hcdamp.dem.coupling.simulate``: the function, in the module
``simulate.py``) once the submodule has been imported; see :class:`Namespace`.
"""

import importlib
import sys
import types

__all__ = ["Namespace", "attach"]


class Namespace(types.ModuleType):
    """Module type of a package with a lazy curated namespace.

    The import system binds a submodule on its package when it first loads it
    (``setattr(package, "simulate", <module simulate>)``).  Where a curated name is also a
    submodule's name, that binding would hide the curated object (the function
    ``simulate``) behind its module, depending on which was imported first.  The binding
    is skipped for such names, so the package attribute is always the curated object (as
    with an eager ``from .simulate import simulate`` in ``__init__.py``); the submodule
    stays importable by its full name (``sys.modules``, ``from ... simulate import x``).
    """

    def __setattr__(self, name, value):
        homes = self.__dict__.get("_lazy_homes", {})
        if (name in homes and isinstance(value, types.ModuleType)
                and value.__name__ == f"{self.__name__}.{name}" and homes[name] != ""):
            return
        super().__setattr__(name, value)


def attach(package, homes):
    """The lazy namespace of `package`: ``__getattr__``, ``__dir__`` and ``__all__``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    homes : dict
        Submodule (relative to `package`, e.g. ``"io"`` or ``"coupling.scene"``) -> the names it
        provides.  The key ``""`` lists subpackages or submodules offered by their own name
        (``"plate"`` -> ``package.plate``).

    Returns
    -------
    tuple
        ``(__getattr__, __dir__, __all__)`` for the package's globals; ``__all__`` sorted.

    Raises
    ------
    ValueError
        A name listed twice.

    Examples
    --------
    In a package's ``__init__.py``::

        from hcdamp.data._lazy import attach

        __getattr__, __dir__, __all__ = attach(__name__, {"io": ["read_recording"]})
    """
    home_of = {}
    for module, names in homes.items():
        for name in names:
            if name in home_of:
                raise ValueError(f"{package}: {name!r} listed twice (in {home_of[name]!r} and {module!r})")
            home_of[name] = module
    pkg = sys.modules[package]
    pkg.__class__ = Namespace
    pkg._lazy_homes = home_of

    def __getattr__(name):
        module = home_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        if module == "":  # a subpackage or submodule by its own name
            value = importlib.import_module(f"{package}.{name}")
        else:
            value = getattr(importlib.import_module(f"{package}.{module}"), name)
        types.ModuleType.__setattr__(pkg, name, value)
        return value

    def __dir__():
        return sorted(set(vars(pkg)) | set(home_of))

    return __getattr__, __dir__, sorted(home_of)
