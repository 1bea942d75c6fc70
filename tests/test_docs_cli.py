"""The generated CLI reference (docs/gen_cli.py) covers every subcommand with its own help text."""

import importlib.util
from pathlib import Path

from hcdamp.validation.cli import command_names

GEN = Path(__file__).resolve().parents[1] / "docs" / "gen_cli.py"


def test_every_subcommand_has_a_section_with_its_help():
    spec = importlib.util.spec_from_file_location("gen_cli", GEN)
    gen_cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen_cli)
    text = gen_cli.cli_markdown()
    for name in command_names():
        assert f"## `hcdamp {name}`" in text and f"usage: hcdamp {name}" in text, name
    # nested subcommands get their own section and usage line too
    for nested in ("plate modes", "plate update", "plate export", "surrogate build", "surrogate table5"):
        assert f"`hcdamp {nested}`" in text and f"usage: hcdamp {nested}" in text, nested
