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

The files of the corpus's manifest (``MANIFEST.md`` beside them) have their expected outcome
in :data:`EXPECTED`: which step ends the chain and a phrase of its error line, and the error
line must name the file it is about.  :data:`WITH_OPTIONS` runs chains a user would run next
on files that need one choice (a DAQ export marks no reference channel), and the roving-hammer
accelerances are identified beside sdypy-EMA's LSCF on the same data (:data:`PEER_SDYPY_EMA`).
"""

import json
import os
import pathlib

import numpy as np
import pytest

from hcdamp.validation.cli import main

ROOT = os.environ.get("HCDAMP_CORPUS")
SKIP_NAMES = {"LICENSE", "LICENCE", "MANIFEST.md", "README.md", "COPYING"}

_GEOMETRY_OFF_PLATE = "is outside the mesh x in [-0.7, 0.7], y in [-0.65, 0.65] m"
_NO_REFERENCE = "no reference channel: none is flagged is_reference or named 'base'/'ref*'; pick one with --reference"
_NO_COORDINATES = "no node coordinates (dataset 15 or 2411)"
_NOT_TIME = "no time-history dataset (58 with function type 1)"
#: Expected outcome of the manifest's files: (the step that ends the chain, None if every step passes;
#: a phrase of its error line).  The error line must also name the file (for expand, given as the sensors).
EXPECTED = {
    "derived/pyuff_showcase_roving_hammer_ascii.uff": (None, None),
    "derived/pyuff_showcase_roving_hammer_58b.uff": (None, None),
    "derived/mpstd_set001_csv_export.csv": ("frf", _NO_REFERENCE),
    "pyuff/data/1858.uff": ("frf", _NOT_TIME),
    "pyuff/data/2411 and 2414.uff": ("expand", "sensor 1Z at (1, 0) m " + _GEOMETRY_OFF_PLATE),
    "pyuff/data/Artemis export - Geometry RPBC_setup_05_14102016_105117.uff": ("expand", _GEOMETRY_OFF_PLATE),
    "pyuff/data/MPSTD#Set001_2024_10_08_10_27_07.uff": ("frf", _NO_REFERENCE),
    "pyuff/data/MPSTD#Set001_2024_10_08_10_27_07_fixed_test.uff": ("frf", _NO_REFERENCE),
    "pyuff/data/NX simulation output.uff": ("expand", "coordinate system 1 of dataset 2420 is not the global frame"),
    "pyuff/data/Sample_UFF58_ascii.uff": ("frf", "channel 'Mic 01.0Scalar' has unknown unit 'Pa'"),
    "pyuff/data/Sample_UFF58b_bin.uff": ("frf", "channel 'Mic 01.0Scalar' has unknown unit 'Pa'"),
    "pyuff/data/Simcenter_nxopen_thickness.uff": ("frf", _NOT_TIME),
    "pyuff/data/TestLab 161 164 18 15 82.uff": ("expand", "sensor 1Z at (-2.4, -0.95) m " + _GEOMETRY_OFF_PLATE),
    "pyuff/data/binary8byte.uff": ("frf", _NO_REFERENCE),
    "pyuff/data/dataset_milestone_in_header.uff": ("frf", "has unknown unit 'Pa'"),
    "pyuff/data/groups_test.uff": ("expand", "sensor 1Z at (200, 10) m " + _GEOMETRY_OFF_PLATE),
    "pyuff/data/heat_engine_housing.uff": ("expand", "sensors 3Z and 5Z are duplicates (same place on the mesh)"),
    "pyuff/data/meas_point_1.txt": ("frf", "unknown recording format '.txt'"),
    "pyuff/data/meas_point_2.txt": ("frf", "unknown recording format '.txt'"),
    "pyuff/data/meas_point_3.txt": ("frf", "unknown recording format '.txt'"),
    "pyuff/data/mesh_Oros-modal_uff15_uff2412.uff": ("expand", "sensor 7Z at (-51.62, 51.62) m " + _GEOMETRY_OFF_PLATE),
    "pyuff/data/mesh_set2412_to_convert.uff": ("expand", "sensor 7Z at (-51.62, 51.62) m " + _GEOMETRY_OFF_PLATE),
    "pyuff/data/mesh_test_uff2412_mixed.uff": ("expand", "sensor 3Z at (1, 0) m " + _GEOMETRY_OFF_PLATE),
    "pyuff/data/non_ascii_header.uff": ("modal", "holds only 5 usable lines; need at least 20"),
    "pyuff/data/sample_dataset58_psd.uff": ("frf", _NOT_TIME),
    "pyuff/data/simcenter_exported_result.uff": ("expand", "sensor 1Z at (500, 1.15e+04) m " + _GEOMETRY_OFF_PLATE),
    "pyuff/data/time-history-not-all-columns-filled.uff": ("frf", _NO_REFERENCE),
    "pyuff/data/uff55 sample_test record10.uff": ("expand", _NO_COORDINATES),
    "pyuff/data/uff55_translation.uff": ("expand", _NO_COORDINATES),
    "pyuff/data/uff55_translation_rotation.uff": ("expand", _NO_COORDINATES),
}
#: Chains a user runs next on files that need one choice: (file, [argv with FILE and TMP placeholders, ...]).
#: The m+p-type export's four accelerometers mark no reference; with the first as the reference the
#: chain runs through both output formats.
WITH_OPTIONS = [
    ("pyuff/data/MPSTD#Set001_2024_10_08_10_27_07.uff",
     [["frf", "FILE", "--reference", "MPS set1 Dof1", "-o", "TMP/frf.nc"], ["modal", "TMP/frf.nc"]]),
    ("pyuff/data/MPSTD#Set001_2024_10_08_10_27_07.uff",
     [["frf", "FILE", "--reference", "MPS set1 Dof1", "-o", "TMP/frf.uff"], ["modal", "TMP/frf.uff"]]),
    ("derived/mpstd_set001_csv_export.csv",
     [["frf", "FILE", "--reference", "MPS set1 Dof1", "-o", "TMP/csv.nc"], ["modal", "TMP/csv.nc"]]),
]
#: sdypy-EMA 0.31.0's LSCF on the roving-hammer accelerances (pyuff's showcase data, 3 locations, band
#: 1-1000 Hz, highest order 60, poles picked with select_closest_poles at hcdamp's frequencies):
#: natural frequencies (Hz) and damping ratios, from tests/bench/bench_corpus_peer.py.
PEER_SDYPY_EMA = {
    "frequency_hz": [51.5169, 142.1765, 278.6626, 460.395, 687.166, 958.531],
    "damping_ratio": [0.0005862, 0.0003658, 0.0001915, 0.0001887, 0.0001652, 0.0001407],
}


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
    rel = str(path.relative_to(ROOT))
    if rel in EXPECTED:
        step, phrase = EXPECTED[rel]
        command, code, lines = done[-1]
        if step is None:
            assert code == 0, (rel, outcome)
        else:
            assert (command, code) == (step, 2), (rel, outcome)
            line = next(ln for ln in lines if ln.startswith("hcdamp: error:"))
            assert phrase in line, (rel, line)
            assert str(path) in line, f"the error line does not name the file: {line}"
    out = os.environ.get("HCDAMP_CORPUS_OUT")
    if out:
        with open(out, "a", encoding="utf-8") as fh:
            fh.write(f"{path.relative_to(ROOT)}\t{kind}\t{' | '.join(outcome)}\n")


def test_corpus_folder_is_given_or_skipped():
    if not ROOT:
        pytest.skip("set HCDAMP_CORPUS to a folder of real measurement files")
    assert _files(), f"HCDAMP_CORPUS={ROOT} holds no files"


def test_manifest_files_are_present():
    """The corpus holds the manifest's files (a partial copy is said, not silently tested less)."""
    if not ROOT:
        pytest.skip("set HCDAMP_CORPUS to a folder of real measurement files")
    missing = [rel for rel in EXPECTED if not (pathlib.Path(ROOT) / rel).is_file()]
    assert not missing, f"HCDAMP_CORPUS={ROOT} lacks {missing}"


@pytest.mark.skipif(not ROOT, reason="set HCDAMP_CORPUS to a folder of real measurement files")
@pytest.mark.parametrize("rel, chain", WITH_OPTIONS, ids=[c[0][-1].rsplit("/", 1)[-1] for _, c in WITH_OPTIONS])
def test_chain_with_the_users_choice_runs(rel, chain, tmp_path, capsys):
    path = pathlib.Path(ROOT) / rel
    if not path.is_file():
        pytest.skip(f"{rel} is not in this corpus")
    for argv in chain:
        argv = [str(path) if a == "FILE" else a.replace("TMP", str(tmp_path)) for a in argv]
        code, err = _step(capsys, argv)
        assert code == 0 and "Traceback" not in err, (argv, err)
    # modes in the band the m+p export excites (its records show two resonances near 1.1 and 1.4 kHz)
    assert main(["modal", argv[-1], "--json"]) == 0
    freqs = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    assert any(1050 < f < 1150 for f in freqs) and any(1350 < f < 1450 for f in freqs), freqs


@pytest.mark.skipif(not ROOT, reason="set HCDAMP_CORPUS to a folder of real measurement files")
@pytest.mark.parametrize("name", ["ascii", "58b"])
def test_roving_hammer_lscf_beside_sdypy_ema(name, capsys):
    """hcdamp's LSCF with defaults on the measured accelerances: frequencies within 0.1% and damping
    within 25% of sdypy-EMA's LSCF on the same FRFs (the issue's targets)."""
    path = pathlib.Path(ROOT) / "derived" / f"pyuff_showcase_roving_hammer_{name}.uff"
    if not path.is_file():
        pytest.skip(f"{path} is not in this corpus (tests/bench/bench_corpus_peer.py --derive writes it)")
    assert main(["modal", str(path), "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    f = np.array([m["frequency_hz"] for m in modes])
    z = np.array([np.nan if m["damping_ratio"] is None else m["damping_ratio"] for m in modes])
    for f_peer, z_peer in zip(PEER_SDYPY_EMA["frequency_hz"], PEER_SDYPY_EMA["damping_ratio"]):
        k = int(np.argmin(np.abs(f - f_peer)))
        assert abs(f[k] / f_peer - 1) < 1e-3, (f_peer, f)
        assert abs(z[k] / z_peer - 1) < 0.25, (f_peer, z[k], z_peer)


@pytest.mark.skipif(not ROOT, reason="set HCDAMP_CORPUS to a folder of real measurement files")
def test_csv_export_gives_the_modes_of_the_uff_recording(tmp_path, capsys):
    """The m+p-type recording as a CSV export (3200 Hz, times printed with 6 decimals: the case once
    refused as non-uniform) gives the modes of the 58b file: the same samples to 7 digits."""
    csv = pathlib.Path(ROOT) / "derived" / "mpstd_set001_csv_export.csv"
    uff = pathlib.Path(ROOT) / "pyuff" / "data" / "MPSTD#Set001_2024_10_08_10_27_07.uff"
    if not (csv.is_file() and uff.is_file()):
        pytest.skip("the m+p-type recording or its CSV export (bench_corpus_peer.py --derive) is not in this corpus")
    modes = []
    for name, rec in (("csv", csv), ("uff", uff)):
        out = tmp_path / f"{name}.nc"
        assert main(["frf", str(rec), "--reference", "MPS set1 Dof1", "-o", str(out)]) == 0
        capsys.readouterr()
        assert main(["modal", str(out), "--json"]) == 0
        modes.append(json.loads(capsys.readouterr().out)["modes"])
    assert len(modes[0]) == len(modes[1]) > 0
    for a, b in zip(*modes):
        assert a["frequency_hz"] == pytest.approx(b["frequency_hz"], rel=1e-4)
        assert a["damping_ratio"] == pytest.approx(b["damping_ratio"], rel=1e-2)
