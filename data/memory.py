"""Memory estimates checked before allocating: refuse with the figure instead of a MemoryError.

A computation whose arrays are sized by the user (cells x particles, simulated seconds x
steps, mesh elements, ...) estimates its peak bytes first and calls :func:`check_memory`;
above :data:`USABLE_FRACTION` of the memory the machine has available it raises
:class:`hcdamp.data.errors.InputError` with one line: what needs how much, how much there is.

The available memory is ``MemAvailable`` of ``/proc/meminfo`` (Linux: free memory plus
reclaimable caches), else ``os.sysconf`` free pages; if neither is known nothing is
refused.  psutil would give the same figure on more systems but is not a dependency;
two reads of the operating system's own numbers do not justify one.
"""

import os

from hcdamp.data.errors import InputError

#: Refuse a computation estimated to need more than this fraction of the available memory.
USABLE_FRACTION = 0.8


def available_bytes():
    """Memory available to a new computation, bytes (None if the system does not say).

    Returns
    -------
    int or None
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def format_bytes(n):
    """``n`` bytes as a short human figure: "512 MB", "3.2 GB", "8e+03 TB".

    Parameters
    ----------
    n : float
        Bytes.

    Returns
    -------
    str
    """
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            v = n / size
            return f"{v:.3g} {unit}" if v < 1e4 else f"{v:.1e} {unit}"
    return f"{n:.0f} B"


def check_memory(need_bytes, what, available=None):
    """Refuse a computation whose estimated peak memory exceeds what the machine has.

    Parameters
    ----------
    need_bytes : float
        Estimated peak bytes of the computation (an estimate: within a factor ~2).
    what : str
        What is computed, for the message ("cell DEM of 1e+12 cells x 27 particles").
    available : int, optional
        Available bytes (default :func:`available_bytes`).

    Raises
    ------
    InputError
        "WHAT needs ~X of memory, Y available".
    """
    available = available_bytes() if available is None else available
    if available is None:
        return
    if need_bytes > USABLE_FRACTION * available:
        raise InputError(f"{what} needs ~{format_bytes(need_bytes)} of memory, {format_bytes(available)} available; "
                         "reduce the problem size")
