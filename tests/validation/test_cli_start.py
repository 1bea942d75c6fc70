"""``hcdamp --help`` starts without the scientific stack; the parsers' choices match their owners.

Timing is measured by ``tests/bench/bench_cli_start.py`` (not here: a timed test fails on a
busy machine).  This guard checks the cause instead: building every subcommand's parser
imports none of numpy, scipy, xarray, h5py, tqdm, matplotlib.
"""

import subprocess
import sys

HEAVY = ("numpy", "scipy", "xarray", "h5py", "h5netcdf", "tqdm", "matplotlib", "numba", "pyuff")


def test_help_imports_nothing_heavy():
    code = ("import sys, hcdamp.validation.cli as c\nc.build_parser()\n"
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]", run.stdout


def test_help_renders_through_main():
    code = ("import sys\nfrom hcdamp.validation.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "--no-progress" in run.stdout and "demo" in run.stdout
    assert run.stdout.strip().splitlines()[-1] == "[]"


def test_choices_are_their_owners():
    from hcdamp.dem.coupling import surrogate
    from hcdamp.dem.coupling.scene import CONTACT_MODELS as SCENE_CONTACTS
    from hcdamp.dem.particles.contact import CONTACT_MODELS
    from hcdamp.ema.frf import ESTIMATORS
    from hcdamp.ema.modal import METHODS
    from hcdamp.expansion.expand import METHODS as EXPANSION
    from hcdamp.validation import choices
    from hcdamp.validation.demo import NOISE
    from hcdamp.validation.simulate import FIDELITIES
    from hcdamp.validation.sweep import FIDELITIES as SWEEP

    assert choices.FRF_ESTIMATORS == tuple(ESTIMATORS)
    from hcdamp.ema.frftype import TYPES
    assert choices.FRF_TYPES == tuple(TYPES)
    assert choices.EMA_METHODS == tuple(METHODS)
    assert choices.EXPANSION_METHODS == tuple(EXPANSION)
    assert choices.CONTACT_MODELS == tuple(CONTACT_MODELS) == tuple(SCENE_CONTACTS)
    assert choices.SIMULATE_FIDELITIES == tuple(FIDELITIES)
    from hcdamp.validation.likeforlike import ESTIMATORS as SIMULATE_ESTIMATORS
    assert choices.SIMULATE_ESTIMATORS == tuple(SIMULATE_ESTIMATORS)
    assert choices.SWEEP_FIDELITIES == tuple(SWEEP)
    assert choices.PAPER_FILLS == tuple(surrogate.PAPER_FILLS)
    assert choices.DEMO_NOISE == NOISE
