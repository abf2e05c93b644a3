"""The worlds of every family for seeds 1-200, generated once for the whole directory (each
generation runs :func:`sim.worlds.validate`)."""

from __future__ import annotations

import pytest

from sim.scenario import Scenario
from sim.worlds import FAMILIES, generate

SEEDS = range(1, 201)


@pytest.fixture(scope="session")
def worlds() -> dict[str, list[Scenario]]:
    """family -> its worlds for seeds 1-200, in seed order."""
    return {family: [generate(family, seed) for seed in SEEDS] for family in FAMILIES}
