"""Suite-wide test options: the seed variant of every seeded physics test.

Layout: the test tree mirrors the package.  The tests of ``hcdamp.<package>.<subpackage>`` live in
``tests/<package>/<subpackage>/`` (``tests/dem/coupling/`` tests ``hcdamp.dem.coupling``,
``tests/ema/`` tests ``hcdamp.ema``), one file per module or per behaviour of a module, named
``test_<module>[_<topic>].py``; repository-wide checks (imports, links, docs, examples) sit at
``tests/`` itself; ``tests/bench/`` holds the benchmarks, run by hand.  Test-only helpers stay
here, never in the installed package.

``HCDAMP_TEST_SEED=k`` (an integer, default 0) runs every test that draws random numbers
(noise, packings, random layouts) with other seeds: a test's seed ``s`` becomes
``s + 1000 k`` (every seed written in the tests is below 1000, so no two tests' variants
collide with each other's defaults).  ``k = 0`` keeps the seeds written in the tests.  A
statistical test must pass for any ``k``: its tolerance comes from the spread of its own
statistic, never from one lucky draw.  Tests that take the ``rng_seed`` fixture are marked
``seeded``, so ``HCDAMP_TEST_SEED=2 python -m pytest -q -m seeded`` runs only them.
"""

import os

import pytest

#: Environment variable selecting the seed variant.
SEED_VARIABLE = "HCDAMP_TEST_SEED"
#: Distance between the seed variants of one test seed.
SEED_STRIDE = 1000


def seed_variant():
    """The variant ``k`` from the environment (0 when unset); a clear error when not an integer."""
    text = os.environ.get(SEED_VARIABLE, "").strip()
    if not text:
        return 0
    try:
        k = int(text)
    except ValueError:
        raise pytest.UsageError(f"{SEED_VARIABLE} must be a non-negative integer, got {text!r}") from None
    if k < 0:
        raise pytest.UsageError(f"{SEED_VARIABLE} must be a non-negative integer, got {text!r}")
    return k


def pytest_configure(config):
    config.addinivalue_line("markers", "seeded: draws random numbers; reseeded by HCDAMP_TEST_SEED")


def pytest_report_header(config):
    return f"{SEED_VARIABLE}={seed_variant()} (seed s -> s + {SEED_STRIDE} k)"


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "rng_seed" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.seeded)


@pytest.fixture(scope="session")
def rng_seed():
    """``rng_seed(s)``: the seed to use where the test was written with seed ``s`` (int >= 0)."""
    k = seed_variant()

    def seed(default):
        if isinstance(default, bool) or not isinstance(default, int) or not 0 <= default < SEED_STRIDE:
            raise ValueError(f"test seeds are integers in [0, {SEED_STRIDE}), got {default!r}")
        return default + SEED_STRIDE * k

    return seed
