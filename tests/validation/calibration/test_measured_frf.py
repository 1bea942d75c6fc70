"""``hcdamp calibrate`` on measured FRFs: identified like the model, the parameter recovered, bad rows refused.

The "measured" FRFs are the forward model's own at a known free mass fraction, written to
files; calibrating on them must identify the same damping the forward model reads and recover
the fraction.
"""

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.validation.calibration import calfile, forward, parameters, run
from hcdamp.validation.cli import main

FILLS = (0.5, 0.861)
TRUE_FRACTION = 0.3
MODES = ("(1,1)", "(3,1)", "(1,3)", "(3,3)")


def _scene(fill):
    t = {"source": "x", "scene": None, "amplitude_g": None, "modes": list(MODES), "skipped": [],
         "configurations": [{"fill": fill, "patches": None, "measured": {}}]}
    return run.configuration_scene(t, t["configurations"][0])


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """Two FRF files of the forward model at the true fraction, a test file naming them, and the model's readings."""
    import warnings

    from hcdamp.dem.coupling.harmonic import solve_scene
    from hcdamp.ema.netcdf import write_frf

    folder = tmp_path_factory.mktemp("campaign")
    rows, readings = [], []
    for fill in FILLS:
        rig = forward.make_rig(_scene(fill))
        maps = [parameters.parameterised_map(m, free_mass_fraction=TRUE_FRACTION) for m in rig.maps]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol, _ = solve_scene(rig.scene, maps=maps, frequency_hz=rig.frequency_hz, plate_and_modes=rig.plate_and_modes)
        name = f"fill{round(100 * fill)}.nc"
        write_frf(sol[["frf", "coherence"]].assign_attrs(sol.attrs), folder / name)
        rows.append(f'[[row]]\nfill_fraction = {fill}\nfrf = "{name}"\n')
        readings.append((forward.evaluate(rig, parameters.values(("free_mass_fraction",), (TRUE_FRACTION,))),
                         forward.evaluate(rig, parameters.values((), ())), folder / name))
    test = folder / "campaign.toml"
    test.write_text(f"modes = {list(MODES)!r}\n".replace("'", '"') + "\n".join(rows))
    return test, readings


def test_measured_frfs_are_read_like_the_model_and_the_fraction_is_recovered(campaign):
    test, readings = campaign
    cal = run.calibrate(calfile.read_test(test), ("free_mass_fraction",))
    from hcdamp.ema.netcdf import read_frf
    from hcdamp.ema.protocol import ema_damping, frf_band, mode_bands

    for c, (truth, prior, path) in zip(cal["calibrated_on"]["configurations"], readings):
        assert c["measured_from"] == str(path) and sorted(c["measured"]) == sorted(MODES)
        # the file is read by the protocol's half-power at the model's a-priori resonances ...
        frf = read_frf(path)
        f0 = prior["frequency_hz"]
        hp, _, _ = ema_damping(frf, "half-power", mode_bands(f0, *frf_band(frf)), f0)
        # ... which is the forward model's reading of the same FRF up to the bands (set at the model's
        # own resonances there): within 2%
        for label, z in c["measured"].items():
            k = prior["labels"].index(label)
            assert z == pytest.approx(hp[k], rel=1e-9)
            assert z == pytest.approx(truth["half-power"][k], rel=0.02)
        assert all(0 <= s < 0.5 for s in c["measured_sd"].values())
    (p,) = cal["parameters"]
    assert p["median"] == pytest.approx(TRUE_FRACTION, rel=0.10)
    assert p["interval_90"][0] <= TRUE_FRACTION <= p["interval_90"][1]


def test_bad_frf_rows_are_refused_on_one_line(campaign, tmp_path, capsys):
    test, _ = campaign
    missing = tmp_path / "missing.toml"
    missing.write_text('modes = ["(1,1)"]\n[[row]]\nfill_fraction = 0.5\nfrf = "nowhere.uff"\n')
    both = tmp_path / "both.toml"
    both.write_text('modes = ["(1,1)"]\n[[row]]\nfill_fraction = 0.5\nfrf = "x.nc"\nexp = [0.03]\n')
    for path, why in ((missing, "nowhere.uff: no such file"), (both, "give exp or frf, not both")):
        assert main(["calibrate", "--test", str(path), "-o", str(tmp_path / "cal.json")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and why in err[0] and not (tmp_path / "cal.json").exists()
    with pytest.raises(InputError, match="no measured counterpart"):
        run.calibrate(calfile.read_test(test), ("free_mass_fraction",), estimator="linearised")
