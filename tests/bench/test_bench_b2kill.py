"""bench.b2kill: the seeded kill moments, the step counts, and the table of a result (the
trials themselves fly in tests/faults/test_b2_kill.py)."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np

from bench import b2kill


def test_the_kill_moments_are_seeded_and_inside_the_avoidance() -> None:
    """GIVEN the default seed and another WHEN 10 kill moments are drawn from each
    THEN the default ones are the same each time, the other seed's differ, and every moment
    is an avoidance event from the first to the last allowed."""
    moments = b2kill.kill_moments()
    assert moments == b2kill.kill_moments(b2kill.TRIALS, b2kill.SEED)
    assert len(moments) == b2kill.TRIALS
    assert moments != b2kill.kill_moments(b2kill.TRIALS, b2kill.SEED + 1)
    assert all(b2kill.FIRST_EVENT <= k <= b2kill.LAST_EVENT for k in moments)


def test_steps_count_after_the_first_time_up_to_and_with_the_second() -> None:
    """GIVEN steps every 0.1 s from 0 to 1 s WHEN counted after 0.2 s up to 0.5 s
    THEN 0.3, 0.4 and 0.5 count: 3 steps."""
    trajectory = SimpleNamespace(t_s=np.round(np.arange(0.0, 1.05, 0.1), 6))
    assert b2kill.steps_between(trajectory, 0.2, 0.5) == 3


def _figures(kill_after: int, hold_wall_s: float, recovery_wall_s: float) -> b2kill.Figures:
    return b2kill.Figures(
        kill_after=kill_after,
        kill_t_s=100.0,
        hold_t_s=110.0,
        hold_wall_s=hold_wall_s,
        hold_steps=100,
        b2_ready_wall_s=0.6,
        welcome_wall_s=1.0,
        recovery_t_s=120.0,
        recovery_wall_s=recovery_wall_s,
        recovery_steps=200,
        recovery_answer="352.0",
        timed_out_seq=7,
        recovery_seq=9,
    )


def test_the_table_lists_every_trial_then_the_median_and_maximum() -> None:
    """GIVEN three trials that held after 0.50, 0.52 and 0.51 s and recovered after 1.0, 1.3
    and 1.1 s
    WHEN reported
    THEN there is a row per trial, and the summary gives hold 510 ms median, 520 max and
    recovery 1100 ms median, 1300 max."""
    trials = [_figures(3, 0.50, 1.0), _figures(5, 0.52, 1.3), _figures(9, 0.51, 1.1)]
    result = {
        "scenario": b2kill.SCENARIO,
        "trials": 3,
        "seed": 1,
        "per_trial": [
            {"trial": i, **dataclasses.asdict(f), "completed": True, "collisions": 0}
            for i, f in enumerate(trials)
        ],
    }
    lines = b2kill.report(result).splitlines()
    assert lines[0].startswith("b2kill: 3 trials of paper-p2p (seed 1)")
    assert [line.split()[:2] for line in lines[3:6]] == [["0", "3"], ["1", "5"], ["2", "9"]]
    assert "hold_wall_s: median 510 ms, max 520 ms" in lines
    assert "recovery_wall_s: median 1100 ms, max 1300 ms" in lines
    assert b2kill.summarize(trials) in b2kill.report(result)
