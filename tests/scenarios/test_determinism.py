"""Determinism of a full SIL run: the same scenario and seed give the same bytes."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from silrun import SilRun

from sim import load_scenario

pytestmark = pytest.mark.slow


def test_the_same_scenario_and_seed_give_a_byte_identical_trajectory(
    flights: Callable[..., SilRun],
) -> None:
    """GIVEN paper-p2p flown with its own seed, and again with that seed given explicitly
    WHEN the two trajectory.csv files are compared
    THEN they are byte for byte the same (and so are the decisions' poses and answers)."""
    seed = load_scenario("paper-p2p").seed
    assert seed is not None
    first = flights("paper-p2p")
    second = flights("paper-p2p", seed=seed)
    assert first.report["seed"] == second.report["seed"] == seed
    one = (first.out_dir / "trajectory.csv").read_bytes()
    two = (second.out_dir / "trajectory.csv").read_bytes()
    assert one.count(b"\n") > 100
    assert one == two
    a, b = first.decisions(), second.decisions()
    assert a.mode == b.mode
    assert (a.answer_heading_deg.tobytes(), a.x_m.tobytes()) == (
        b.answer_heading_deg.tobytes(),
        b.x_m.tobytes(),
    )
