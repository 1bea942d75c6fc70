"""Stability maps on small grids: the warning thresholds of the code against the maps they come from."""

import argparse
import json
import time

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.particles.engine import default_contact, time_step_limit
from hcdamp.expansion.diagnostics import MIN_PINNED_GAP
from hcdamp.validation.cli import main
from hcdamp.validation.commands.study import run
from hcdamp.validation.studies.dem_stability import RESTITUTION_TOLERANCE, engine_refuses, restitution_map
from hcdamp.validation.studies.ema_maps import noise_map, separation_map
from hcdamp.validation.studies.expansion_stability import MAC_BROKEN, pinned_gap_map


@pytest.fixture(scope="module")
def gap_map(rng_seed):
    return pinned_gap_map(modes=(1, 2), n_gaps=6, seed=rng_seed(0))


def test_ems_mac_falls_as_the_gap_closes(gap_map):
    mac, gap = gap_map["mac"].values, gap_map["gap"].values
    # Far from the pinned spectrum (the model's own frequency, gap > 70%) EMS recovers the
    # shape through 2% noise; at 0.3% from a pinned frequency it has lost > 0.09 of MAC.
    assert np.all(gap[:, 0] > 0.7) and np.all(mac[:, 0] > 0.99)
    assert np.all(gap[:, -1] == pytest.approx(0.003, rel=1e-6))
    assert np.all(mac[:, 0] - mac[:, -1] > 0.09), mac
    # Each sweep degrades as the gap closes (noise is white, so allow 0.01 of wobble).
    assert np.all(np.diff(mac, axis=1) < 0.01), mac
    # Mode 2 (321 Hz) breaks: MAC < 0.9 close to the 554 Hz pinned frequency.
    assert mac[1, -1] < MAC_BROKEN


def test_ems_warning_threshold_against_the_map(gap_map):
    """expansion.diagnostics.MIN_PINNED_GAP: every broken expansion (MAC < 0.9) is warned, and
    every case outside the threshold is trustworthy (MAC > 0.9) and quiet."""
    mac, gap, warned = (gap_map[v].values for v in ("mac", "gap", "warned"))
    assert gap_map.attrs["threshold"] == MIN_PINNED_GAP
    assert np.all(warned[mac < MAC_BROKEN])
    outside = np.abs(gap) >= MIN_PINNED_GAP
    assert outside.any() and np.all(mac[outside] > MAC_BROKEN) and not warned[outside].any()
    assert np.all(warned[~outside])


def test_dem_restitution_error_grows_with_dt_and_the_engine_refuses_past_the_tolerance():
    ds = restitution_map(dt_factors=(0.3, 1.0, 1.5, 2.0, 5.0), speeds=(0.1, 1.0))
    err, refused, factors = ds["error"].values, ds["refused"].values, ds["dt_factor"].values
    assert np.all(np.diff(err[:, :4], axis=1) > 0), err  # grows with dt until the blow-up
    # Tsuji-Hertz is self-similar: the error depends on dt / contact time only (same at both speeds).
    np.testing.assert_allclose(err[0], err[1], rtol=0.05)
    # The engine refuses exactly the steps above its limit ...
    assert np.array_equal(refused, np.broadcast_to(factors > 1.0, refused.shape))
    # ... which is where the map leaves the tolerance: accepted steps within it, refused ones outside.
    assert err[~refused].max() < RESTITUTION_TOLERANCE < err[refused].min()
    # At 5x the limit the integrator creates energy (restitution > 1): a real breakdown.
    assert np.all(ds["mean_error"].values[:, -1] > 1 / ds.attrs["restitution"] - 1)


def test_engine_refusal_is_sharp_at_the_limit():
    contact = default_contact()
    for v in (0.1, 1.0):
        lim = time_step_limit(contact, v)
        assert not engine_refuses(0.999 * lim, v, contact)
        assert engine_refuses(1.001 * lim, v, contact)


def test_stability_cli_writes_every_part(tmp_path, capsys):
    t = time.process_time()
    assert main(["study", "stability", "--part", "expansion", "dem", "--quick", "--json", "-o", str(tmp_path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"expansion", "dem"}
    for name in ("stability_expansion", "stability_dem"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
        assert json.loads((tmp_path / f"{name}.json").read_text()) == doc[name.split("_")[1]]
    assert any(c["warned"] for c in doc["expansion"]["cases"])
    assert {c["refused"] for c in doc["dem"]["cases"]} == {True, False}
    assert time.process_time() - t < 60


def test_stability_cli_rejects_an_unknown_part(tmp_path, capsys):
    with pytest.raises(InputError, match="unknown part"):
        run(argparse.Namespace(study="stability", part=["bogus"], methods="lscf"))
    assert main(["study", "stability", "--part", "bogus", "-o", str(tmp_path / "out")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_ema_error_grows_with_noise_and_the_noisiest_case_warns(rng_seed):
    ds = noise_map(noise=(0.005, 0.2), seeds=(rng_seed(0), rng_seed(1)))
    med, warned = ds["median_error"].values, ds["warned_fraction"].values
    # White noise on an exact sweep: damping error grows ~linearly with the noise (x40 here).
    assert np.all(med[1] > 5 * med[0]), med
    # At 0.5% noise every method is within 0.5% and silent; at 20% every one flags its interval.
    assert np.all(ds["max_error"].values[0] < 0.005) and not warned[0].any()
    assert np.all(warned[1] == 1.0)


def test_ema_close_modes_fail_loudly():
    """Two equal modes: accurate and quiet when far apart, any failure (> 5%) comes with a warning."""
    ds = separation_map(separation=(1.5, 3.0, 6.0))
    err, close, loud = (ds[v].values for v in ("damping_error", "warned", "any_warning"))
    methods = list(ds["method"].values)
    assert np.all(err[-1] < 0.01) and not loud[-1].any()  # 6 ζf apart
    assert np.all(loud[err > 0.05])
    # At 1.5 ζf the -3 dB methods merge the peaks (> 50% error) while LSCF still separates them.
    hp, lscf = methods.index("half-power"), methods.index("lscf")
    assert err[0, hp] > 0.5 and err[0, lscf] < 0.01
    # The close-mode warning thresholds (3 ζf for the -3 dB methods, 2 ζf for LSCF) hold:
    # it fires at 3 ζf for half-power and at 1.5 ζf for LSCF.
    assert close[1, hp] and close[0, lscf]


@pytest.mark.parametrize("call", [
    lambda: pinned_gap_map(modes=(0,)), lambda: pinned_gap_map(min_gap=0.0), lambda: pinned_gap_map(n_gaps=1),
    lambda: restitution_map(dt_factors=(0.0, 1.0)), lambda: restitution_map(speeds=(-1.0,)),
    lambda: noise_map(noise=(-0.1,)), lambda: separation_map(separation=(0.0, 1.0)),
], ids=["mode0", "gap0", "one-gap", "dt0", "speed<0", "noise<0", "sep0"])
def test_maps_reject_bad_grids(call):
    with pytest.raises(InputError):
        call()
