"""The one exception type for bad input, shared by every hcdamp package.

Every function that rejects a user's input (a file, an array, a parameter) raises
:class:`InputError` with a message that names what is wrong and, where it helps,
what would be right.  The command line turns it into one line on stderr and exit
status 2 (see :mod:`hcdamp.validation.errors`).  Programming errors stay ordinary
exceptions and keep their traceback.
"""


class InputError(ValueError):
    """Bad user input: a corrupt file, an impossible parameter, mismatched data."""


class about:
    """Context manager: an :class:`InputError` raised inside names `source` (prefixed if it does not already).

    ``with about(path): reader(path)`` turns "channel 'base' has unknown unit 'furlong'"
    into "rec.csv: channel 'base' has unknown unit 'furlong'", so every error line says
    which file is wrong.

    Parameters
    ----------
    source : str or os.PathLike
        The file (or other input) being read.
    """

    def __init__(self, source):
        self.source = str(source)

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if isinstance(exc, InputError) and self.source not in str(exc):
            raise InputError(f"{self.source}: {exc}") from exc.__cause__
        return False
