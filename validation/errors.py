"""Turn bad input into one line on stderr and exit status 2, for every command."""

import sys

from data.errors import InputError

EXIT_BAD_INPUT = 2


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
        status = func(args)
    except InputError as exc:
        print(f"hcdamp: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"hcdamp: error: {exc.strerror}: {exc.filename}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("hcdamp: interrupted", file=sys.stderr)
        return 130
    return 0 if status is None else int(status)
