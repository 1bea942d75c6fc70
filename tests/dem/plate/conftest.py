"""Shared plate models for the tests (built once per session: assembly is the slow part)."""

import pytest

from hcdamp.dem.plate import build_plate, solve_modes


@pytest.fixture(scope="session")
def plate56():
    """Table 1's clamped plate on the 56x52 mesh (25 mm elements; the default is finer and slower)."""
    return build_plate(mesh="56x52")


@pytest.fixture(scope="session")
def modes56(plate56):
    return solve_modes(plate56, count=12)


@pytest.fixture(scope="session")
def small_plate():
    """A coarse clamped plate for structural checks."""
    return build_plate(mesh="10x8")
