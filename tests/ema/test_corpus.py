"""Real measurement files gathered from public repositories: every one processes or fails in one line.

Runs only when ``HCDAMP_CORPUS`` names a folder of such files (see
``docs/notes/2026-12-19-real-files.md`` for how the corpus is gathered and its
manifest); the files are not part of the repository.  For every file the chain that
applies to what it holds runs through the CLI with default settings:

- FRFs (58 types 4/5): ``modal FILE -o modes.uff``, then ``expand modes.uff --model
  builtin --sensors FILE`` when the file also holds node coordinates;
- time histories (58 type 1): ``frf FILE -o frf.uff``, then ``modal frf.uff``;
- shapes (55): ``expand FILE --model builtin --sensors FILE``;
- geometry only (15/2411): ``expand`` of a one-mode CSV on its first sensor;
- anything else (and ``.csv``/``.txt``): ``frf FILE``.

Each step must exit 0, or exit 2 with one ``hcdamp: error:`` line (other stderr lines
only ``hcdamp: warning``/``note`` lines) and no traceback; a failed step ends the chain.
``HCDAMP_CORPUS_OUT`` (optional) names a file that receives one outcome line per file.
"""

import os
import pathlib

import pytest

from hcdamp.validation.cli import main

ROOT = os.environ.get("HCDAMP_CORPUS")
SKIP_NAMES = {"LICENSE", "LICENCE", "MANIFEST.md", "README.md", "COPYING"}


def _files():
    if not ROOT:
        return []
    return sorted(p for p in pathlib.Path(ROOT).rglob("*") if p.is_file() and p.name not in SKIP_NAMES
                  and not p.name.startswith("LICENSE"))


def classify(path):
    """What a file holds: "frf", "time", "shapes", "geometry" or "other"."""
    if path.suffix.lower() not in (".uff", ".unv"):
        return "other"
    from hcdamp.data.errors import InputError
    from hcdamp.ema.uff import read_uff_headers

    try:
        headers = read_uff_headers(path)
    except InputError:
        return "other"
    types = {h["type"] for h in headers}
    funcs = {int(h["func_type"]) for h in headers if h["type"] == 58}
    if funcs & {4, 5}:
        return "frf"
    if 1 in funcs:
        return "time"
    if 55 in types:
        return "shapes"
    if types & {15, 2411}:
        return "geometry"
    return "other"


def _step(capsys, argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, err


def run_chain(path, tmp, capsys):
    """Run the chain for one file; return [(command, exit code, stderr lines)]."""
    kind = classify(path)
    steps = []
    if kind == "frf":
        modes = tmp / "modes.uff"
        steps.append(["modal", path, "-o", modes])
        if _has_geometry(path):
            steps.append(["expand", modes, "--model", "builtin", "--sensors", path])
    elif kind == "time":
        steps.append(["frf", path, "-o", tmp / "frf.uff"])
        steps.append(["modal", tmp / "frf.uff"])
    elif kind == "shapes":
        steps.append(["expand", path, "--model", "builtin", "--sensors", path])
    elif kind == "geometry":
        from hcdamp.data.errors import InputError
        from hcdamp.ema.uff_geometry import read_sensors_uff

        try:
            name = str(read_sensors_uff(path)["channel"].values[0])
        except InputError:  # the expand step says why, in its one line
            name = "1Z"
        (tmp / "one.csv").write_text(f"mode,frequency_hz,{name}\n1,100.0,1.0\n")
        steps.append(["expand", tmp / "one.csv", "--model", "builtin", "--sensors", path])
    else:
        steps.append(["frf", path, "-o", tmp / "frf.nc"])
    done = []
    for argv in steps:
        code, err = _step(capsys, argv)
        done.append((" ".join(str(a) if a != path else "FILE" for a in argv[:1]), code, err.splitlines()))
        if code != 0:
            break
    return kind, done


def _has_geometry(path):
    from hcdamp.ema.uff import read_uff_headers

    return any(h["type"] in (15, 2411) for h in read_uff_headers(path))


@pytest.mark.skipif(not ROOT, reason="set HCDAMP_CORPUS to a folder of real measurement files")
@pytest.mark.parametrize("path", _files(), ids=lambda p: str(p.relative_to(ROOT)) if ROOT else str(p))
def test_file_processes_or_fails_in_one_line(path, tmp_path, capsys):
    kind, done = run_chain(path, tmp_path, capsys)
    outcome = []
    for command, code, lines in done:
        errors = [ln for ln in lines if ln.startswith("hcdamp: error:")]
        others = [ln for ln in lines if not ln.startswith(("hcdamp: error:", "hcdamp: warning", "hcdamp: note",
                                                            "hcdamp modal:", "hcdamp: mode"))]
        assert not any("Traceback" in ln for ln in lines), lines
        if code == 0:
            outcome.append(f"{command}: ok")
        else:
            assert code == 2 and len(errors) == 1 and not others, (command, code, lines)
            outcome.append(f"{command}: exit 2: {errors[0][len('hcdamp: error: '):]}")
    out = os.environ.get("HCDAMP_CORPUS_OUT")
    if out:
        with open(out, "a", encoding="utf-8") as fh:
            fh.write(f"{path.relative_to(ROOT)}\t{kind}\t{' | '.join(outcome)}\n")


def test_corpus_folder_is_given_or_skipped():
    if not ROOT:
        pytest.skip("set HCDAMP_CORPUS to a folder of real measurement files")
    assert _files(), f"HCDAMP_CORPUS={ROOT} holds no files"
