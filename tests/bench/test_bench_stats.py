"""bench.stats: latency statistics by nearest rank and the floor ratios (the percentile itself,
controller_b1.stats.nearest_rank, is tested in tests/controller_b1/test_stats.py)."""

from __future__ import annotations

import math
import random

import pytest

from bench import stats

SEED = 20240607


def test_percentiles_of_one_to_a_thousand_are_the_nearest_ranks() -> None:
    """GIVEN latencies 1..1000 us in shuffled order
    WHEN summarised
    THEN each percentile is the sample at rank ceil(q n): 500, 900, 990, 999, max 1000."""
    samples = [i * 1000 for i in range(1, 1001)]
    random.Random(SEED).shuffle(samples)
    out = stats.latency_stats(samples)
    assert out == {
        "n": 1000,
        "p50_us": 500.0,
        "p90_us": 900.0,
        "p99_us": 990.0,
        "p999_us": 999.0,
        "max_us": 1000.0,
    }
    assert tuple(out) == stats.STAT_KEYS


@pytest.mark.parametrize("size", [1, 2, 7, 100, 1001])
def test_percentiles_are_ordered_measured_samples(size: int) -> None:
    """GIVEN seeded random latencies of several sizes
    WHEN summarised
    THEN p50 <= p90 <= p99 <= p99.9 <= max, and every figure is one of the samples."""
    rng = random.Random(SEED + size)
    samples = [rng.randrange(10_000, 5_000_000) for _ in range(size)]
    out = stats.latency_stats(samples)
    figures = [out[key] for key in stats.STAT_KEYS[1:]]
    assert figures == sorted(figures), f"seed {SEED + size}"
    assert {round(f * 1000) for f in figures} <= set(samples)
    assert out["n"] == size


def test_a_single_stall_shows_at_p999_and_max_but_not_p99() -> None:
    """GIVEN 999 latencies of 100 us and one of 50 ms
    WHEN summarised
    THEN p99 stays 100 us while p99.9 is 100 us (rank 999) and max shows the stall."""
    out = stats.latency_stats([100_000] * 999 + [50_000_000])
    assert out["p99_us"] == 100.0
    assert out["p999_us"] == 100.0
    assert out["max_us"] == 50_000.0


def test_no_samples_reports_zero_count_and_nan_figures() -> None:
    """GIVEN a run in which every reply was lost
    WHEN summarised
    THEN n is 0 and every latency figure is NaN rather than an error."""
    out = stats.latency_stats([])
    assert out["n"] == 0
    assert all(math.isnan(out[key]) for key in stats.STAT_KEYS[1:])


def test_floor_ratios_divide_decision_by_each_floor_at_p50_and_p99() -> None:
    """GIVEN decision 300/900 us, raw 100/300 us and zmq 150/0 us at p50/p99
    WHEN the ratios are taken
    THEN they are 3, 3, 2 and NaN (a zero floor gives no ratio)."""
    decision = {"p50_us": 300.0, "p99_us": 900.0}
    raw = {"p50_us": 100.0, "p99_us": 300.0}
    zmq_echo = {"p50_us": 150.0, "p99_us": 0.0}
    out = stats.floor_ratios(decision, raw, zmq_echo)
    assert set(out) == {
        "decision/raw_tcp_p50",
        "decision/raw_tcp_p99",
        "decision/zmq_echo_p50",
        "decision/zmq_echo_p99",
    }
    assert out["decision/raw_tcp_p50"] == 3.0
    assert out["decision/raw_tcp_p99"] == 3.0
    assert out["decision/zmq_echo_p50"] == 2.0
    assert math.isnan(out["decision/zmq_echo_p99"])
