"""The repository refers only to itself: no path of a development machine, no link out of the clone.

A person cloning the repository has neither the folder beside it that the project was developed
with nor that machine's absolute paths, so no tracked file may name them, and every relative link
in the Markdown pages must resolve to a file of the clone.
"""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Built by concatenation so that this file does not match itself.
FORBIDDEN = [b"../" + b"shared", b"/" + b"work/"]
# Files allowed to keep such a path for now (none).
PENDING = set()
LINK = re.compile(r"\]\(([^)\s]+)\)")


def tracked_files():
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [name for name in out.decode().split("\0") if name]


def test_no_tracked_file_names_a_path_outside_the_clone():
    offenders = []
    for name in tracked_files():
        path = ROOT / name
        if name in PENDING or not path.is_file():
            continue
        data = path.read_bytes()
        offenders += [f"{name}: {pattern.decode()}" for pattern in FORBIDDEN if pattern in data]
    assert not offenders, offenders


def test_markdown_links_resolve_inside_the_clone():
    pages = [ROOT / "README.md", ROOT / "BENCHMARKS.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").rglob("*.md"))]
    broken = []
    for page in pages:
        if "_build" in page.parts or "_generated" in page.parts:
            continue
        for target in LINK.findall(page.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue  # a web address or an anchor in the same page
            resolved = (page.parent / target.split("#", 1)[0]).resolve()
            if ROOT not in resolved.parents and resolved != ROOT or not resolved.exists():
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert not broken, broken
