"""Whether a command draws progress bars: only on a terminal, unless the user says otherwise.

A progress bar written to a file or a pipe is noise in the log (carriage returns, one
line per refresh) and breaks "one line per error" for whoever reads stderr.  Default:
a bar when stderr is a terminal.  ``hcdamp --progress CMD`` / ``hcdamp --no-progress CMD``
(global) or ``CMD --progress`` / ``CMD --no-progress`` (per command) override it.
"""

import sys


def add_progress_options(parser):
    """Add ``--progress`` / ``--no-progress`` to a command's parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--progress", dest="force_progress", action="store_true",
                       help="progress bar on stderr even when it is not a terminal")
    group.add_argument("--no-progress", dest="no_progress", action="store_true",
                       help="no progress bar (default: a bar only when stderr is a terminal)")


def wanted(args):
    """True when the command should draw progress bars on stderr.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments: the command's ``no_progress`` / ``force_progress`` and the
        global ``progress`` (None, True or False), any of them absent.

    Returns
    -------
    bool
    """
    if getattr(args, "no_progress", False):
        return False
    if getattr(args, "force_progress", False):
        return True
    chosen = getattr(args, "progress", None)
    if chosen is not None:
        return bool(chosen)
    return sys.stderr.isatty()
