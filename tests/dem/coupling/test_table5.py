"""L1 with the shipped maps on the paper's scene: the bare plate reproduces Table 3; particles add
damping and mass.  The comparison with Table 5 itself is reported (BENCHMARKS.md (surrogate)), not
asserted: the paper's values are the target of a comparison, never of a fit."""

import numpy as np
import pytest

from hcdamp.data import load_bare_modes
from hcdamp.validation.sweep import table5_study


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    import os

    os.environ["HCDAMP_CACHE"] = str(tmp_path_factory.mktemp("empty_cache"))  # the shipped maps only
    try:
        return table5_study([0.0, 0.75])
    finally:
        del os.environ["HCDAMP_CACHE"]


def test_bare_plate_reproduces_table3(table):
    bare = table.isel(case=0)
    t3 = load_bare_modes()
    np.testing.assert_allclose(bare.damping_ratio_hb, t3.damping_ratio, rtol=1e-9)  # exactly Table 3
    np.testing.assert_allclose(bare.damping_ratio, t3.damping_ratio, rtol=0.03)  # EMA of the L1 FRFs
    np.testing.assert_allclose(bare.frequency, t3.frequency, rtol=0.05)


def test_particles_add_damping_and_mass(table):
    bare, treated = table.isel(case=0), table.isel(case=1)
    assert float(treated.particle_mass_kg) == pytest.approx(0.3203, rel=1e-3)  # 2400 cells x 27 spheres
    assert (treated.damping_ratio_hb > bare.damping_ratio_hb).all()
    assert (treated.rigid_frequency < bare.frequency).all()  # L0: attached mass lowers every mode
    assert np.isfinite(treated.cell_accel).all() and (treated.cell_accel > 0).all()


def test_table5_cli_prints_one_strict_json_document(table, capsys):
    import json

    from hcdamp.validation.cli import main

    assert main(["surrogate", "table5", "--fill", "0", "--ema", "none", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    modes = doc["cases"][0]["modes"]
    t3 = load_bare_modes()
    assert [m["label"] for m in modes] == list(t3.label.values)
    np.testing.assert_allclose([m["damping_ratio_hb"] for m in modes], t3.damping_ratio, rtol=1e-9)


def test_table5_cli_bad_fill(capsys, tmp_path):
    from hcdamp.validation.cli import main

    out = tmp_path / "t5.nc"
    assert main(["surrogate", "table5", "--fill", "75", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fill fraction" in err[0]
    assert not out.exists()
