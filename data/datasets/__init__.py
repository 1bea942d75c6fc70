"""Data contracts: one module per kind of dataset hcdamp reads, builds and writes.

Each module owns its kind's schema (documented in its docstring), ``SCHEMA_VERSION``, a
constructor that every producer builds through and a complete validator that every reader
calls; the validators raise :class:`hcdamp.data.errors.InputError` with one line naming
the source and the cause.

- :mod:`hcdamp.data.datasets.recording`: time histories (:func:`make_recording`, :func:`check_recording`);
- :mod:`hcdamp.data.datasets.frf`: FRFs, measured or simulated (:func:`make_frf`, :func:`check_frf`);
- :mod:`hcdamp.data.datasets.modes`: identified modes (:func:`make_modes`, :func:`check_modes`);
- :mod:`hcdamp.data.datasets.dfmap`: describing-function maps, one or two harmonics
  (:func:`make_dfmap`, :func:`check_dfmap`);
- :mod:`hcdamp.data.datasets.simulation`: the result of a simulation at any fidelity
  (:func:`make_simulation`, :func:`check_simulation`).
"""

from hcdamp.data.datasets.dfmap import check_dfmap, make_dfmap
from hcdamp.data.datasets.frf import check_frf, make_frf
from hcdamp.data.datasets.modes import check_modes, make_modes
from hcdamp.data.datasets.recording import check_recording, make_recording
from hcdamp.data.datasets.simulation import check_simulation, make_simulation

__all__ = ["check_dfmap", "check_frf", "check_modes", "check_recording", "check_simulation",
           "make_dfmap", "make_frf", "make_modes", "make_recording", "make_simulation"]
