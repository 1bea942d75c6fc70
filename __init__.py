"""hcdamp: experimental modal analysis and a coupled DEM–plate virtual shaker test for honeycomb
sandwich panels whose cells are filled with damping particles.

The distribution installs one import root, ``hcdamp``, whose subpackages are the repository's
top-level folders (a setuptools ``package-dir`` mapping, see ``pyproject.toml``):

``hcdamp.data``
    reference tables, loaders, errors, the data contracts (bottom layer);
``hcdamp.ema``
    recordings → FRFs → natural frequencies and damping ratios;
``hcdamp.expansion``
    measured shapes expanded onto the FE mesh, correlation;
``hcdamp.dem``
    the plate FE model, the cell DEM and the coupled simulator;
``hcdamp.validation``
    the command line, the report, studies (top layer).

``ema``, ``expansion`` and ``dem`` never import one another.  Each subpackage offers a curated
namespace (its ``__all__``: ``hcdamp.ema.estimate_frf``, ``hcdamp.dem.coupling.simulate``, ...), and
every name, subpackages included, is loaded on first use (:mod:`hcdamp.data._lazy`): importing
``hcdamp`` loads none of numpy, scipy or xarray (the command line starts fast).
"""

from hcdamp.data._lazy import attach

__version__ = "0.1.0"

__getattr__, __dir__, __all__ = attach(__name__, {"": ["data", "dem", "ema", "expansion", "validation"]})
__all__ = ["__version__", *__all__]
