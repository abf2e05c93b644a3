"""bench.backend: the commanded headings, the figures of a run, and a short real measurement."""

from __future__ import annotations

import math

import pytest

from bench import backend


def test_the_heading_turns_97_deg_at_the_first_cycle_and_every_200_after() -> None:
    """GIVEN a start heading of 300 deg and 401 cycles
    WHEN the commanded headings are drawn
    THEN cycles 0-199 fly 37 deg (300 + 97, wrapped), 200-399 fly 134 deg and cycle 400 231 deg."""
    headings = backend.commanded_headings(300.0, 401)
    assert len(headings) == 401
    assert set(headings[:200]) == {37.0}
    assert set(headings[200:400]) == {134.0}
    assert headings[400] == 231.0


def test_the_figures_are_nearest_rank_and_the_factor_is_taken_at_the_median() -> None:
    """GIVEN cycles of 1..1000 us WHEN summarised for a 0.1 s period
    THEN p50 is 500 us, p99 990 us, max 1000 us, and 0.1 s per 500 us is 200x real time."""
    out = backend.figures([i * 1000 for i in range(1, 1001)])
    assert (out["n"], out["p50_us"], out["p99_us"], out["max_us"]) == (1000, 500.0, 990.0, 1000.0)
    assert out["sim_s_per_wall_s"] == pytest.approx(200.0)
    assert math.isnan(backend.figures([])["sim_s_per_wall_s"])


def test_a_short_run_times_every_cycle_of_each_scenario() -> None:
    """GIVEN the open and paper-p2p scenarios WHEN 100 cycles of each are timed
    THEN each reports 100 cycles with ordered percentiles, faster than real time, and the table
    has a row per scenario."""
    result = backend.run(("open", "paper-p2p"), cycles=100)
    assert list(result["scenarios"]) == ["open", "paper-p2p"]
    for figures in result["scenarios"].values():
        assert figures["n"] == 100
        assert figures["p50_us"] <= figures["p90_us"] <= figures["p99_us"] <= figures["max_us"]
        assert figures["sim_s_per_wall_s"] > 1.0
    rows = backend.report(result).splitlines()
    assert [r.split()[0] for r in rows[3:]] == ["open", "paper-p2p"]
