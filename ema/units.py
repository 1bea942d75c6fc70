"""Units of measured channels: the table lives in :mod:`hcdamp.data.units`.

Kept so that ``hcdamp.ema.units`` still imports (a re-export, not a copy): the data
contracts of :mod:`hcdamp.data.datasets` check unit strings too, and ``hcdamp.data`` must
not import ``hcdamp.ema``.
"""

from hcdamp.data.units import (  # noqa: F401  (re-exported)
    G,
    INCH,
    LBF,
    SI,
    UNITS,
    canonical_unit,
    quantity,
    ratio_units,
    unit_factor,
)
