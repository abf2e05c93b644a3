"""sim.campaign.stats: the Wilson interval, the nearest-rank coverage percentiles, the worst
order and the summary of campaign rows."""

from __future__ import annotations

import math
import random

import pytest

from sim.campaign.stats import coverage_percentiles, summarize, wilson_interval, worst_order


def _row(mission: str, collisions: int = 0, coverage: float = 1.0, status: str = "ok") -> dict:
    return {
        "mission": mission,
        "completed": status == "ok",
        "collisions": collisions if status == "ok" else None,
        "coverage": coverage if status == "ok" else None,
        "exit_status": status,
    }


def test_wilson_interval_matches_published_values() -> None:
    """GIVEN counts with published 95 % Wilson intervals (Newcombe 1998, table I: 81/263 gives
    0.2553-0.3662; 0/10 gives 0-0.2775) WHEN computed THEN they agree to 4 decimals, and the
    interval holds the observed rate."""
    low, high = wilson_interval(81, 263)
    assert (round(low, 4), round(high, 4)) == (0.2553, 0.3662)
    low, high = wilson_interval(0, 10)
    assert low == 0.0 and round(high, 4) == 0.2775
    low, high = wilson_interval(10, 10)
    assert round(low, 4) == 0.7225 and high == 1.0


def test_wilson_interval_without_trials_is_everything_and_bad_counts_fail() -> None:
    """GIVEN no trials THEN [0, 1]; GIVEN more successes than trials THEN a ValueError."""
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="3/2"):
        wilson_interval(3, 2)


def test_wilson_interval_is_symmetric_and_narrows_with_n() -> None:
    """GIVEN k of n and n - k of n THEN mirrored intervals; GIVEN the same rate at 10x n THEN a
    narrower interval."""
    rng = random.Random(12)
    for _ in range(50):
        n = rng.randint(1, 500)
        k = rng.randint(0, n)
        low, high = wilson_interval(k, n)
        mlow, mhigh = wilson_interval(n - k, n)
        assert math.isclose(low, 1.0 - mhigh, abs_tol=1e-12)
        assert math.isclose(high, 1.0 - mlow, abs_tol=1e-12)
        assert low <= k / n <= high
    assert (lambda a, b: a[1] - a[0] > b[1] - b[0])(
        wilson_interval(3, 20), wilson_interval(30, 200)
    )


def test_coverage_percentiles_are_nearest_rank_samples() -> None:
    """GIVEN 20 coverages 0.81 .. 1.00 WHEN summarised THEN min is the smallest, p5 the 1st
    sample (rank ceil(0.05 * 20) = 1) and p50 the 10th; with 21 samples p5 is the 2nd."""
    values = [0.80 + 0.01 * i for i in range(20, 0, -1)]
    result = coverage_percentiles(values)
    assert result["min"] == pytest.approx(0.81)
    assert result["p5"] == pytest.approx(0.81)
    assert result["p50"] == pytest.approx(0.90)
    assert coverage_percentiles([*values, 0.5])["p5"] == pytest.approx(0.81)
    assert coverage_percentiles([]) == {"min": None, "p5": None, "p50": None}


def test_summary_counts_failures_apart_and_rates_collisions_among_flown() -> None:
    """GIVEN 4 flown missions (one with 2 collisions) and 2 failures WHEN summarised THEN the
    collision rate is 1 of 4 with its Wilson interval, the failures are counted by status and
    left out of the coverage."""
    rows = [
        _row("a", coverage=0.9),
        _row("b", collisions=2, coverage=0.5),
        _row("c", coverage=0.95),
        _row("d", coverage=0.99),
        _row("e", status="failed"),
        _row("f", status="timeout"),
    ]
    summary = summarize(rows, {"missions_per_core_hour": 100.0})
    assert summary["missions"] == 6 and summary["flown"] == 4 and summary["failed"] == 2
    assert summary["failed_by_status"] == {"failed": 1, "timeout": 1}
    assert summary["with_collisions"] == 1 and summary["collisions_total"] == 2
    assert summary["collision_rate"] == 0.25
    assert summary["collision_rate_95"] == list(wilson_interval(1, 4))
    assert summary["coverage"] == {"min": 0.5, "p5": 0.5, "p50": 0.9}
    assert summary["throughput"] == {"missions_per_core_hour": 100.0}


def test_worst_order_is_collisions_then_coverage_then_id() -> None:
    """GIVEN rows in any order WHEN ordered worst first THEN most collisions lead, ties go to
    the lower coverage, then the id; failures are not in it."""
    rows = [
        _row("z", coverage=0.4),
        _row("y", collisions=1, coverage=0.99),
        _row("x", collisions=3, coverage=1.0),
        _row("w", coverage=0.4),
        _row("v", status="failed"),
        _row("u", coverage=0.2),
    ]
    assert [r["mission"] for r in worst_order(rows)] == ["x", "y", "u", "w", "z"]


def test_summary_gives_the_reachable_coverage_and_the_margins_cost() -> None:
    """GIVEN 3 flown missions with reachable coverage and margin cost, one row without them (a
    report from before they existed) and a failure WHEN summarised THEN the reachable coverage
    percentiles are of the three, and the margin cost counts the missions that lost any area
    to it, with the largest loss and the median."""
    rows = [
        {**_row("a", coverage=0.9), "coverage_reachable": 0.99, "margin_unreachable_m2": 0.0},
        {**_row("b", coverage=0.8), "coverage_reachable": 0.95, "margin_unreachable_m2": 12.5},
        {**_row("c", coverage=0.7), "coverage_reachable": 0.97, "margin_unreachable_m2": 3.0},
        _row("d", coverage=0.6),
        _row("e", status="failed"),
    ]
    summary = summarize(rows)
    assert summary["coverage_reachable"] == {"min": 0.95, "p5": 0.95, "p50": 0.97}
    assert summary["margin_unreachable_m2"] == {"missions_with_cost": 2, "max": 12.5, "p50": 3.0}
    assert summary["coverage"]["min"] == 0.6


def test_summary_counts_the_missions_held_blocked_for_as_long_as_a_waypoint_is_waited_for() -> None:
    """GIVEN flown missions whose longest blocked hovers are 0, 120, 600 and 19,107 s, a row
    without the figure (an older report) and a failure WHEN summarised THEN the longest is
    19,107 s and two missions reach the 600 s after which B1 gives a waypoint up."""
    rows = [
        {**_row("a"), "longest_blocked_s": 0.0},
        {**_row("b"), "longest_blocked_s": 120.0},
        {**_row("c"), "longest_blocked_s": 600.0},
        {**_row("d"), "longest_blocked_s": 19107.0},
        _row("e"),
        {**_row("f", status="failed"), "longest_blocked_s": 50000.0},
    ]
    assert summarize(rows)["blocked"] == {
        "longest_s": 19107.0,
        "missions_over_long_s": 2,
        "long_s": 600.0,
    }


def test_summary_splits_the_path_over_the_ideal_into_the_lanes_and_the_revisits() -> None:
    """GIVEN three flown missions with an ideal length of 100 m, paths of 130, 150 and 200 m of
    which 0, 20 and 60 m came from the first revisit round on, plans of 120, 125 and 130 m, a
    row from before the split (path 400 m), a row with no ideal length and a failure WHEN
    summarised THEN the medians over the ideal are: path 1.5 of the four, and of the three
    with the split, plan 1.25, lanes 1.3 and revisits 0.2."""
    split = ("ideal_length_m", "path_length_m", "revisit_path_m", "planned_length_m")
    rows = [
        {**_row("a"), **dict(zip(split, (100.0, 130.0, 0.0, 120.0), strict=True))},
        {**_row("b"), **dict(zip(split, (100.0, 150.0, 20.0, 125.0), strict=True))},
        {**_row("c"), **dict(zip(split, (100.0, 200.0, 60.0, 130.0), strict=True))},
        {**_row("d"), "ideal_length_m": 100.0, "path_length_m": 400.0},
        {**_row("e"), "path_length_m": 90.0},
        {**_row("f", status="failed"), "ideal_length_m": 100.0, "path_length_m": 1.0},
    ]
    shares = summarize(rows)["path_over_ideal"]
    assert shares == pytest.approx({"path": 1.5, "planned": 1.25, "lanes": 1.3, "revisits": 0.2})
