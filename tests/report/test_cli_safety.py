"""Data safety and error hygiene of every ``hcdamp`` command that writes.

An output that is one of the inputs (same path, hard link), has the wrong extension or
sits in a folder that cannot be written is refused before any work: exit status 2, one
line on stderr naming the file, the input's bytes unchanged.  Errors are one line that
names the user's file; sizes beyond the machine's memory are refused with the figure.
"""

import os
import sys
import warnings
from argparse import Namespace
from importlib import resources

import numpy as np
import pytest

from hcdamp import ema
from hcdamp.data import load_sensors, read_sensors_csv, to_sensors_csv
from hcdamp.data.atomic import atomic_path
from hcdamp.data.errors import InputError
from hcdamp.data.memory import check_memory
from hcdamp.ema.synth import default_modes, exact_frf
from hcdamp.validation.cli import main
from hcdamp.validation.errors import run_guarded

SENSORS = str(resources.files("hcdamp.data").joinpath("sensors.csv"))
SCENE = str(resources.files("hcdamp.data").joinpath("scenes", "paper_centre.toml"))


def _cli(capsys, argv):
    status = main([str(a) for a in argv])
    out = capsys.readouterr()
    return status, out.out, out.err


def _refused(capsys, argv, protected, *needles):
    """Run `argv`: exit 2, nothing on stdout, exactly one stderr line containing `needles`, `protected` unchanged."""
    before = {p: p.read_bytes() for p in protected}
    status, out, err = _cli(capsys, argv)
    lines = err.strip().splitlines()
    assert status == 2, err
    assert out == ""
    assert len(lines) == 1 and lines[0].startswith("hcdamp: error:"), err
    for needle in needles:
        assert needle in lines[0], lines[0]
    for p, data in before.items():
        assert p.read_bytes() == data, f"{p} was modified"
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A short two-channel recording (UFF 58b) and an exact FRF file (NetCDF) of the synth's modal model."""
    root = tmp_path_factory.mktemp("safety")
    t = np.arange(4096) / 1024.0
    base = np.sin(2 * np.pi * 50 * t) + 0.3 * np.sin(2 * np.pi * 130 * t)
    rec = ema.make_recording(np.stack([1.5 * base, base]), ["1Z", "base"], 1024.0)
    ema.write_recording_uff(rec, root / "rec.uff")
    truth = default_modes(load_sensors())
    f = np.arange(10.0, 1000.0, 0.5)
    frf = exact_frf(truth, f)
    ema.write_frf(frf, root / "frf.nc")
    return root


# --- an output that is an input -------------------------------------------------------------------------------

def test_frf_refuses_to_overwrite_its_recording(files, capsys):
    rec = files / "rec.uff"
    _refused(capsys, ["frf", rec, "-o", rec], [rec], str(rec), "input")


def test_frf_refuses_a_hard_link_to_its_recording(files, tmp_path, capsys):
    rec = files / "rec.uff"
    link = tmp_path / "link.uff"
    os.link(rec, link)
    _refused(capsys, ["frf", rec, "-o", link], [rec], str(link), "same file")


def test_frf_refuses_a_wrong_extension_and_a_folder_that_is_a_file(files, tmp_path, capsys):
    rec = files / "rec.uff"
    _refused(capsys, ["frf", rec, "-o", tmp_path / "frf.csv"], [rec], "frf.csv", "format")
    blocker = tmp_path / "blocker"
    blocker.write_text("a file, not a folder")
    _refused(capsys, ["frf", rec, "-o", blocker / "sub" / "frf.nc"], [rec, blocker], "not a directory")
    (tmp_path / "dir.nc").mkdir()
    _refused(capsys, ["frf", rec, "-o", tmp_path / "dir.nc"], [rec], "is a directory")


def test_modal_refuses_to_overwrite_its_frf(files, capsys):
    frf = files / "frf.nc"
    _refused(capsys, ["modal", frf, "--method", "half-power", "-o", frf], [frf], str(frf), "input")


def test_expand_refuses_to_overwrite_its_modes(files, tmp_path, capsys):
    modes = tmp_path / "modes.nc"
    status, _, err = _cli(capsys, ["modal", files / "frf.nc", "--method", "half-power", "--band", "100", "990",
                                   "-o", modes])
    assert status == 0, err
    _refused(capsys, ["expand", modes, "--model", "builtin", "--mesh", "14x13", "--sensors", SENSORS, "-o", modes],
             [modes], str(modes), "input")
    _refused(capsys, ["expand", modes, "--model", "builtin", "--mesh", "14x13", "--sensors", SENSORS,
                      "-o", tmp_path / "expanded.csv"], [modes], "format")


def test_simulate_refuses_to_write_over_its_scene(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_bytes(open(SCENE, "rb").read())
    # a TOML is not an output format: the scene is not replaced by NetCDF
    _refused(capsys, ["simulate", scene, "--fidelity", "L0", "--fill", "0", "-o", scene], [scene], "format")
    link = tmp_path / "frf.nc"
    os.link(scene, link)  # a hard link with an output suffix
    _refused(capsys, ["simulate", link, "--fidelity", "L0", "--fill", "0", "-o", link], [scene], "input")


def test_report_and_demo_refuse_an_output_folder_that_is_a_file(files, capsys):
    frf = files / "frf.nc"
    _refused(capsys, ["report", "--test", frf, "-o", frf], [frf], str(frf), "not a directory")
    _refused(capsys, ["demo", "--out", frf], [frf], str(frf), "not a directory")


def test_plate_export_sweep_and_study_refuse_a_file_as_folder(files, tmp_path, capsys):
    frf = files / "frf.nc"
    _refused(capsys, ["plate", "export", frf, "--mesh", "4x4"], [frf], str(frf), "not a directory")
    scene = tmp_path / "scene.toml"
    scene.write_bytes(open(SCENE, "rb").read())
    _refused(capsys, ["sweep", scene, "--fill", "0.5", "-o", scene], [scene], str(scene))
    _refused(capsys, ["study", "stability", "--part", "dem", "-o", frf], [frf], str(frf), "not a directory")


def test_surrogate_outputs_are_checked_before_the_run(tmp_path, capsys):
    _refused(capsys, ["surrogate", "table5", "--fill", "0", "-o", tmp_path / "t5.csv"], [], "format")
    _refused(capsys, ["surrogate", "build", "--fill", "0.5", "--quick", "-o", tmp_path / "map.txt"], [], "format")
    assert list(tmp_path.iterdir()) == []


# --- one-line errors naming the file --------------------------------------------------------------------------

def test_a_directory_is_reported_as_a_directory(tmp_path, capsys):
    (tmp_path / "rec.uff").mkdir()
    _refused(capsys, ["frf", tmp_path / "rec.uff", "-o", tmp_path / "frf.nc"], [], "rec.uff", "is a directory")
    _refused(capsys, ["modal", tmp_path / "rec.uff"], [], "rec.uff", "is a directory")


def test_unit_errors_name_the_file(tmp_path, capsys):
    csv = tmp_path / "rec.csv"
    csv.write_text("time [s],1Z [furlong],base [g]\n0,1,2\n0.01,1,2\n0.02,1,2\n")
    _refused(capsys, ["frf", csv, "-o", tmp_path / "frf.nc"], [csv], str(csv), "unknown unit")


def test_unreadable_modes_file_of_report_is_one_line_naming_it(files, tmp_path, capsys):
    junk = tmp_path / "modes.nc"
    junk.write_bytes(b"not an HDF5 file\n" * 10)
    _refused(capsys, ["report", "--test", files / "frf.nc", "--modes", junk, "-o", tmp_path / "rep"], [junk],
             str(junk), "not a readable NetCDF/HDF5 file")
    assert not (tmp_path / "rep").exists()


def test_library_messages_are_folded_into_one_line(capsys):
    def multi_line(args):
        raise InputError("first line\n  second line\n")

    def h5py_like(args):
        raise OSError("Unable to synchronously open file (file signature not found)\n"
                      "  (unable to open file: name = 'data/rec.nc', errno = 0)")

    assert run_guarded(multi_line, Namespace()) == 2
    assert capsys.readouterr().err == "hcdamp: error: first line second line\n"
    assert run_guarded(h5py_like, Namespace()) == 2
    assert capsys.readouterr().err == "hcdamp: error: data/rec.nc: not a NetCDF/HDF5 file\n"


def test_atomic_write_errors_name_the_destination_not_the_temporary_file(tmp_path):
    dest = tmp_path / "frf.nc"
    with pytest.raises(OSError) as exc:
        with atomic_path(dest) as tmp:
            raise OSError(28, "No space left on device", str(tmp))
    assert exc.value.filename == str(dest) and ".frf.nc." not in str(exc.value)
    with pytest.raises(OSError) as exc:
        with atomic_path(dest) as tmp:
            raise OSError(f"Unable to create file (unable to open file: name = '{tmp}', errno = 28)")
    assert f"name = '{dest}'" in str(exc.value) and ".frf.nc." not in str(exc.value)
    assert list(tmp_path.iterdir()) == []  # no temporary file left


def test_numpy_runtime_warnings_stay_off_a_non_terminal_stderr(capsys):
    def noisy(args):
        np.log(np.zeros(3))  # RuntimeWarning: divide by zero encountered in log
        np.mean(np.zeros(0))  # RuntimeWarning: Mean of empty slice
        warnings.warn("mode 3: estimate at risk")  # warnings of the project's: shown, one line each
        warnings.warn("stepped sine not steady at 130 Hz;\nlengthen the dwell", RuntimeWarning)
        return 0

    assert not sys.stderr.isatty()
    assert run_guarded(noisy, Namespace()) == 0
    assert capsys.readouterr().err == ("hcdamp: warning: mode 3: estimate at risk\n"
                                       "hcdamp: warning: stepped sine not steady at 130 Hz; lengthen the dwell\n")


def test_cell_progress_only_on_a_terminal(monkeypatch, capsys):
    """``hcdamp cell`` drew its bar on any stderr once duration x cells exceeded 2 s."""
    import hcdamp.dem.particles.response as response

    seen = []

    def fake(*args, progress, **kwargs):
        seen.append(progress)
        raise InputError("stop here")

    monkeypatch.setattr(response, "cell_response", fake)
    argv = ["cell", "--fill", "0.5", "--frequency", "100", "--accel", "2", "--duration", "10", "--cells", "8"]
    for extra, expected in (([], False), (["--progress"], True), (["--no-progress"], False)):
        assert main(argv + extra) == 2
        assert seen[-1] is expected
    assert main(["--progress"] + argv) == 2 and seen[-1] is True
    capsys.readouterr()


# --- sizes checked before allocating ----------------------------------------------------------------------------

@pytest.mark.parametrize("argv, what", [
    (["cell", "--fill", "0.75", "--frequency", "100", "--accel", "2", "--cells", "1000000000000"], "1e+12 cells"),
    (["cell", "--fill", "0.75", "--frequency", "100", "--accel", "2", "--duration", "1e12"], "1e+18 time steps"),
    (["plate", "modes", "--mesh", "100000x100000"], "100000x100000 mesh"),
])
def test_sizes_beyond_memory_are_refused_with_the_figure(argv, what, capsys):
    line = _refused(capsys, argv, [], what, "needs ~", "available")
    assert "TB of memory" in line


def test_check_memory_known_answers():
    check_memory(1e9, "one GB", available=8e9)
    with pytest.raises(InputError, match=r"ten GB needs ~10 GB of memory, 8 GB available"):
        check_memory(1e10, "ten GB", available=8e9)


def test_size_estimates_of_ordinary_runs_are_modest():
    """The default plate mesh and a default cell run must stay far below any machine's memory."""
    from hcdamp.dem.particles.response import response_bytes
    from hcdamp.dem.plate.mesh import model_bytes

    assert 3e8 < model_bytes(112, 104) < 1e9  # measured peak 431 MB above the imports
    assert response_bytes(27, 8, 100.0, 1.0, 5) < 1e7


# --- the demo's sensors CSV -------------------------------------------------------------------------------------

def test_sensor_csv_round_trips_numpy_coordinates_as_plain_floats():
    sensors = load_sensors()
    sensors = sensors.assign_coords(x=("channel", sensors["x"].values.astype(np.float64) + 0.0))
    text = to_sensors_csv(sensors)
    assert "np." not in text and "float64" not in text
    back = read_sensors_csv(text, source="round trip")
    np.testing.assert_array_equal(back["x"].values, sensors["x"].values)
    np.testing.assert_array_equal(back["y"].values, sensors["y"].values)
    assert list(back["channel"].values) == list(sensors["channel"].values)


def test_frf_memory_is_checked_before_the_spectra(files, tmp_path, monkeypatch, capsys):
    """The FRF arrays grow with the line count (fs / resolution); refused with the figure if they do not fit."""
    from hcdamp.data import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 100_000)  # a 100 kB machine
    rec = files / "rec.uff"
    out = tmp_path / "frf.nc"
    # 1024 Hz / 0.5 Hz = 2048 points per segment: 1025 lines x 2 channels x 2 x 2 x 16 B x 3 + buffers = 0.52 MB
    _refused(capsys, ["frf", rec, "-o", out, "--resolution", "0.5"], [rec], "FRF of 2 channels", "1025 lines",
             "100 kB available")
    assert not out.exists()
    monkeypatch.setattr(memory, "available_bytes", lambda: 10_000_000)
    status, _, err = _cli(capsys, ["frf", rec, "-o", out, "--resolution", "0.5"])
    assert status == 0, err


@pytest.mark.parametrize("exc, line", [
    (FileNotFoundError(2, "No such file or directory", "rec.nc"), "rec.nc: No such file"),
    (PermissionError(13, "Permission denied", "out/frf.nc"), "out/frf.nc: permission denied"),
    (IsADirectoryError(21, "Is a directory", "frf.nc"), "frf.nc: is a directory"),
    (NotADirectoryError(20, "Not a directory", "file/frf.nc"), "file/frf.nc: a component of the path is not a directory"),
    (FileNotFoundError(2, "Unable to synchronously open file (unable to open file: name = 'x/rec.nc', errno = 2,\n"
                          " error message = 'No such file or directory')"), "x/rec.nc: No such file"),
    (OSError(28, "No space left on device", "frf.nc"), "frf.nc: No space left on device"),
])
def test_os_errors_become_one_line_naming_the_file(exc, line, capsys):
    def fail(args):
        raise exc

    assert run_guarded(fail, Namespace()) == 2
    assert capsys.readouterr().err == f"hcdamp: error: {line}\n"


def test_a_directory_given_as_a_file_is_named_so(tmp_path, capsys):
    """ema.io and the pipeline raise FileNotFoundError for anything that is not a file: a directory says so."""
    (tmp_path / "rec.nc").mkdir()

    def fail(args):
        raise FileNotFoundError(2, "No such file", str(tmp_path / "rec.nc"))

    assert run_guarded(fail, Namespace()) == 2
    assert capsys.readouterr().err == f"hcdamp: error: {tmp_path / 'rec.nc'}: is a directory\n"


def test_report_progress_only_on_a_terminal(files, tmp_path, monkeypatch, capsys):
    """``hcdamp report`` drew its stage bar on any stderr."""
    import hcdamp.validation.pipeline as pipeline

    def fake(test, model, out, settings, progress=None, **kwargs):
        for stage in ("FRF", "modes", "report"):
            progress(stage)
        return {"html": "r.html", "pdf": "r.pdf"}

    monkeypatch.setattr(pipeline, "report_from_files", fake)
    argv = ["report", "--test", str(files / "frf.nc"), "-o", str(tmp_path / "rep")]
    assert main(argv) == 0
    assert capsys.readouterr().err == ""
    assert main(argv + ["--progress"]) == 0
    assert "report" in capsys.readouterr().err
