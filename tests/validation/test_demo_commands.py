"""The demo's report lists the commands that reproduce it: each one runs, as printed, and writes what it names."""

import json
import shlex
from pathlib import Path

import pytest

from hcdamp.data import read_sensors_csv
from hcdamp.validation.cli import main
from hcdamp.validation.demo import run_demo


@pytest.mark.slow
@pytest.mark.long
def test_every_reproduce_command_of_the_demo_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    res = run_demo(tmp_path / "demo out", duration_s=25.0, progress=False)  # a space in the folder name, on purpose
    doc = json.loads((tmp_path / "demo out" / "report.json").read_text())
    commands = doc["commands"]
    assert len(commands) >= 7
    # the sensors CSV the expand command reads: plain floats (numpy 2 printed np.float64(0.0) there)
    sensors_csv = res["cache"] / "sensors.csv"
    assert "np.float64" not in sensors_csv.read_text()
    assert read_sensors_csv(sensors_csv.read_text()).sizes["channel"] == 13
    for line in commands:
        argv = shlex.split(line, comments=True)
        assert argv[0] == "hcdamp", line
        status = main(argv[1:])
        captured = capsys.readouterr()
        assert status == 0, f"{line}\n{captured.err}"
        for flag in ("-o", "--out"):
            if flag in argv:
                written = Path(argv[argv.index(flag) + 1])
                assert written.exists(), f"{line}: {written} not written"
        if "--json" in argv:
            json.loads(captured.out)
    assert (tmp_path / "demo out" / "report.html").is_file()
