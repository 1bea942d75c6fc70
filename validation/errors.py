"""Turn bad input into one line on stderr and exit status 2, for every command.

Every error line names the user's file and the cause: library messages spanning several
lines are folded into one, operating-system and HDF5 errors are mapped to "no such
file", "is a directory", "permission denied", "not a NetCDF/HDF5 file", and the
temporary file of an atomic write is never named (:mod:`hcdamp.data.atomic` renames it back).

Warnings raised while a command runs are collected and printed after it, one folded
``hcdamp: warning:`` line each.  numpy's own floating-point and reduction warnings
("divide by zero encountered in log", "Mean of empty slice": the estimates that meet
them report NaN with a reason) reach stderr only when it is a terminal; the project's
``RuntimeWarning`` s (an estimate at risk) always do.  On error only the error line is
printed.
"""

import os
import re
import sys
import warnings

from hcdamp.data.errors import InputError

EXIT_BAD_INPUT = 2

_H5_NAME = re.compile(r"name = '([^']*)'")
_H5_ERRNO = re.compile(r"errno = (\d+)")
#: The messages of numpy's floating-point errors and empty/NaN reductions.
_NUMPY_NOISE = re.compile(r"encountered in |Mean of empty slice|Degrees of freedom <= 0|All-NaN (slice|axis)")


def one_line(text):
    """`text` with its lines joined by single spaces (library messages carry newlines)."""
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


def describe_os_error(exc):
    """One line "FILE: cause" for an OSError from Python, h5py or a reader.

    Parameters
    ----------
    exc : OSError

    Returns
    -------
    str
    """
    message = one_line(exc.args[0] if exc.args and exc.errno is None else exc.strerror or exc)
    name = exc.filename
    if name is None:
        m = _H5_NAME.search(message)
        name = m.group(1) if m else None
    errno = exc.errno
    if errno is None:
        m = _H5_ERRNO.search(message)
        errno = int(m.group(1)) if m else None
    if isinstance(exc, FileNotFoundError) or errno == 2:
        if name is not None and os.path.isdir(name):
            cause = "is a directory"
        else:
            cause = "No such file"
    elif isinstance(exc, IsADirectoryError) or errno == 21:
        cause = "is a directory"
    elif isinstance(exc, NotADirectoryError) or errno == 20:
        cause = "a component of the path is not a directory"
    elif isinstance(exc, PermissionError) or errno == 13:
        cause = "permission denied"
    elif "file signature not found" in message or "not an hdf5 file" in message.lower():
        cause = "not a NetCDF/HDF5 file"
    else:
        cause = message
    return f"{name}: {cause}" if name is not None else cause


def _show(caught):
    """Print the collected warnings, one folded line each, duplicates once."""
    seen = set()
    terminal = sys.stderr.isatty()
    for w in caught:
        if issubclass(w.category, RuntimeWarning) and _NUMPY_NOISE.search(str(w.message)) and not terminal:
            continue
        text = one_line(w.message)
        if text in seen:
            continue
        seen.add(text)
        print(f"hcdamp: warning: {text}", file=sys.stderr)


def run_guarded(func, args):
    """Call ``func(args)``; report :class:`InputError` and unreadable files as one line.

    Parameters
    ----------
    func : callable
        A command's implementation, returning an exit status (or None for 0).
    args : argparse.Namespace
        Parsed command-line arguments.

    Returns
    -------
    int
        The command's status, or 2 for bad input.
    """
    try:
        with warnings.catch_warnings(record=True) as caught:
            status = func(args)
    except InputError as exc:
        print(f"hcdamp: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print("hcdamp: error: out of memory: the problem is larger than this machine's memory", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"hcdamp: error: {describe_os_error(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("hcdamp: interrupted", file=sys.stderr)
        return 130
    _show(caught)
    return 0 if status is None else int(status)
