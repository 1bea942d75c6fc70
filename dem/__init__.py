"""dem: the sandwich plate's FE model, the particle DEM of a honeycomb cell, and the coupled simulator.

Three subpackages (loaded on first use, :mod:`hcdamp.data._lazy`):

- :mod:`hcdamp.dem.plate`: the MITC4 plate model, its modes, model updating, FE exchange;
- :mod:`hcdamp.dem.particles`: the cell DEM (ensembles of cells, harmonic response of one cell);
- :mod:`hcdamp.dem.coupling`: scenes, the fidelity plan and :func:`hcdamp.dem.coupling.simulate`
  at L0 (loaded plate), L1 (harmonic balance with describing-function maps) or L2 (coupled transient).
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {"": ["coupling", "particles", "plate"]})
