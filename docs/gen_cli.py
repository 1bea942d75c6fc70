"""Write the CLI reference page from the argument parsers (``validation.cli.build_parser``).

Run by ``docs/conf.py`` at every documentation build, so the page is generated from the code and
never copied by hand; it can also be run alone::

    python docs/gen_cli.py docs/_generated/cli.md

Written here rather than with sphinx-argparse because that extension (0.6) fails on this Sphinx (9)
when a help text contains inline markup; the page below is plain Markdown of each parser's own
``format_help()`` output, which is exactly what ``hcdamp ... --help`` prints.
"""

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _subparsers(parser):
    """(name, parser) of the subcommands of `parser`, in their order."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices.items())
    return []


def _sections(parser, path, depth):
    """Markdown sections of `parser` (named `path`) and, recursively, of its subcommands."""
    lines = [f"{'#' * depth} `{path}`", "", "```text", parser.format_help().rstrip(), "```", ""]
    for name, sub in _subparsers(parser):
        lines += _sections(sub, f"{path} {name}", min(depth + 1, 4))
    return lines


def cli_markdown():
    """The whole reference as Markdown text."""
    os.environ.setdefault("COLUMNS", "100")  # argparse wraps help to the terminal width
    from hcdamp.validation.cli import build_parser

    parser = build_parser()
    lines = []
    for name, sub in _subparsers(parser):
        lines += _sections(sub, f"hcdamp {name}", 2)
    top = ["## `hcdamp`", "", "```text", parser.format_help().rstrip(), "```", ""]
    return "\n".join(top + lines)


def write_if_changed(path, text):
    """Write `text` to `path` only when it differs (so Sphinx rebuilds the page only then)."""
    path = Path(path)
    if not path.exists() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return path


def write(path):
    """Write the CLI reference to `path` (when it changed)."""
    return write_if_changed(path, cli_markdown())


if __name__ == "__main__":
    print(write(sys.argv[1] if len(sys.argv) > 1 else ROOT / "docs" / "_generated" / "cli.md"))
