"""Full SIL runs: ``auh-sil run`` with the real ``auh-b2`` and ``auh-b1`` against the simulator.

Each built-in scenario is flown once per pytest run and shared by every test that looks at it
(CI has two cores and 15 minutes for the whole suite), through the ``flights`` fixture.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest
from silrun import SilRun, fly


@pytest.fixture(scope="session")
def flights(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., SilRun]:
    """``flights(scenario, seed=None, tag="")``: this pytest run's one flight of that scenario
    (a new ``tag`` flies it again)."""
    cache: dict[tuple[str, int | None, str], SilRun] = {}

    def get(scenario: str, seed: int | None = None, tag: str = "") -> SilRun:
        key = (scenario, seed, tag)
        if key not in cache:
            out_dir = tmp_path_factory.mktemp(f"sil-{scenario}{tag}")
            args = [scenario] + ([] if seed is None else ["--seed", str(seed)])
            cache[key] = fly(args, out_dir)
        return cache[key]

    return get
