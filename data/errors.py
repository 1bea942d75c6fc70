"""The one exception type for bad input, shared by every hcdamp package.

Every function that rejects a user's input (a file, an array, a parameter) raises
:class:`InputError` with a message that names what is wrong and, where it helps,
what would be right.  The command line turns it into one line on stderr and exit
status 2 (see :mod:`validation.errors`).  Programming errors stay ordinary
exceptions and keep their traceback.
"""


class InputError(ValueError):
    """Bad user input: a corrupt file, an impossible parameter, mismatched data."""
