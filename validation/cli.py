"""The ``hcdamp`` command line.

Each module of :mod:`hcdamp.validation.commands` contributes one subcommand through two
names: ``register(subparsers)`` adds its parser and sets ``func`` on it, and the
function it sets takes the parsed arguments and returns an exit status.  Bad input
becomes one line on stderr and exit status 2 (:mod:`hcdamp.validation.errors`).  A module is
named after its subcommand, so ``hcdamp NAME ...`` imports only that module (the
scientific stack behind the other commands stays unloaded); ``hcdamp --help`` imports
them all, and their ``register`` needs no numpy, xarray or scipy (heavy modules are
imported where a command runs; the choices come from :mod:`hcdamp.validation.choices`).
"""

import argparse
import importlib
import pkgutil
import sys

from hcdamp.validation import commands
from hcdamp.validation.errors import EXIT_BAD_INPUT, run_guarded


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line and exit status 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"hcdamp: error: {message}\n")


def command_names():
    """Names of the subcommands: the modules of :mod:`hcdamp.validation.commands`, sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(commands.__path__))


def build_parser(names=None):
    """Return the argument parser with the subcommands `names` (default: all)."""
    parser = _Parser(prog="hcdamp", description=__doc__.splitlines()[0])
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bars on stderr (default: only when stderr is a terminal)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in command_names() if names is None else names:
        importlib.import_module(f"{commands.__name__}.{name}").register(sub)
    return parser


def main(argv=None):
    """Entry point of the ``hcdamp`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    first = next((a for a in argv if not a.startswith("-")), None)
    args = build_parser([first] if first in command_names() else None).parse_args(argv)
    return run_guarded(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
