"""Shared plate models for the tests (built once per session: assembly is the slow part)."""

import pytest

from dem.plate import build_plate, solve_modes


@pytest.fixture(scope="session")
def default_plate():
    """Table 1's clamped plate on the default mesh."""
    return build_plate()


@pytest.fixture(scope="session")
def default_modes(default_plate):
    return solve_modes(default_plate, count=12)


@pytest.fixture(scope="session")
def small_plate():
    """A coarse clamped plate for structural checks."""
    return build_plate(mesh="10x8")
