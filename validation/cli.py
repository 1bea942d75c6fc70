"""The ``hcdamp`` command line.

Each module of :mod:`validation.commands` contributes one subcommand through two
names: ``register(subparsers)`` adds its parser and sets ``func`` on it, and the
function it sets takes the parsed arguments and returns an exit status.  Bad input
becomes one line on stderr and exit status 2 (:mod:`validation.errors`).
"""

import argparse
import importlib
import pkgutil
import sys

from validation import commands
from validation.errors import EXIT_BAD_INPUT, run_guarded


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line and exit status 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"hcdamp: error: {message}\n")


def build_parser():
    """Return the argument parser with every subcommand of :mod:`validation.commands`."""
    parser = _Parser(prog="hcdamp", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"{commands.__name__}.{info.name}").register(sub)
    return parser


def main(argv=None):
    """Entry point of the ``hcdamp`` console script."""
    args = build_parser().parse_args(argv)
    return run_guarded(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
