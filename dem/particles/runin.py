"""The run-in of a particle bed: how a poured bed is shaken before it is used.

A bed settled from a random pour is not stationary under vibration: near lift-off its
dissipation falls by up to 40% over its first 100-300 cycles (BENCHMARKS.md, session 4).
L2's representative cells and the L1 maps' cells therefore get the same run-in, a pure
sine of :data:`RUN_IN_G` at :data:`RUN_IN_HZ` for :data:`RUN_IN_CYCLES` cycles, and are
settled again (:meth:`hcdamp.dem.particles.engine.CellEnsemble.run_in`).  After it the map points
stay within their scatter.
"""

from hcdamp.data.errors import InputError

#: Peak acceleration of the run-in sine, g.
RUN_IN_G = 2.0
#: Frequency of the run-in sine, Hz.
RUN_IN_HZ = 250.0
#: Cycles of the run-in (0: the bed as poured and settled).
RUN_IN_CYCLES = 160


def check_run_in(accel_g, frequency_hz, cycles, where="run-in"):
    """Raise InputError unless `cycles` is an integer >= 0 and `accel_g` (g), `frequency_hz` (Hz) are positive.

    `where` names the setting in the message (a scene key, a map grid field).
    """
    if not (isinstance(cycles, int) and not isinstance(cycles, bool) and cycles >= 0
            and accel_g > 0 and frequency_hz > 0):
        raise InputError(f"{where}: a run-in needs an integer number of cycles >= 0 and a positive "
                         f"acceleration and frequency, got {cycles!r} cycles of {accel_g!r} g at {frequency_hz!r} Hz")
