"""controller_b1.stats: the one nearest-rank percentile and B1's p50/p99/max summary."""

from __future__ import annotations

import random

import pytest

from controller_b1.stats import nearest_rank, summary

SEED = 20240607


def test_nearest_rank_refuses_a_quantile_outside_zero_one() -> None:
    """GIVEN samples WHEN asked for the 0 or 1.5 quantile THEN it says which range is valid."""
    with pytest.raises(ValueError, match=r"quantile must be in \(0, 1\], got 0"):
        nearest_rank([1.0], 0.0)
    with pytest.raises(ValueError, match=r"got 1\.5"):
        nearest_rank([1.0], 1.5)


def test_nearest_rank_refuses_no_samples() -> None:
    """GIVEN no samples WHEN any quantile is asked THEN it says there are none."""
    with pytest.raises(ValueError, match="nearest_rank: no samples"):
        nearest_rank([], 0.5)


def test_nearest_rank_is_the_sample_at_rank_ceil_q_n() -> None:
    """GIVEN 1..10 WHEN asked for 0.5, 0.51, 0.9, 1.0 and a tiny quantile
    THEN it gives 5, 6, 9, 10 and 1: the sample at rank ceil(q n), never an interpolation."""
    ordered = [float(i) for i in range(1, 11)]
    assert nearest_rank(ordered, 0.5) == 5.0
    assert nearest_rank(ordered, 0.51) == 6.0
    assert nearest_rank(ordered, 0.9) == 9.0
    assert nearest_rank(ordered, 1.0) == 10.0
    assert nearest_rank(ordered, 1e-9) == 1.0


def test_nearest_rank_of_one_sample_is_that_sample_at_every_quantile() -> None:
    """GIVEN one sample WHEN asked for p0.1, p50 and p100 THEN each is that sample, as a float."""
    for quantile in (0.001, 0.5, 1.0):
        out = nearest_rank([7], quantile)
        assert out == 7.0 and isinstance(out, float)


def test_summary_gives_p50_p99_and_max_of_unsorted_values() -> None:
    """GIVEN 1..200 in shuffled order WHEN summarised
    THEN p50 is 100 (rank 100), p99 198 (rank 198) and max 200."""
    values = [float(i) for i in range(1, 201)]
    random.Random(SEED).shuffle(values)
    assert summary(values) == {"p50": 100.0, "p99": 198.0, "max": 200.0}


def test_summary_of_nothing_is_all_none() -> None:
    """GIVEN no values (a generator that yields none) WHEN summarised THEN every figure is None."""
    assert summary(iter(())) == {"p50": None, "p99": None, "max": None}
