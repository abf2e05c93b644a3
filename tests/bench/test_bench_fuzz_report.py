"""bench.fuzz.report and bench.fuzz.good: the good client's split and summary, B2's memory
growth, the goals and the table of a campaign."""

from __future__ import annotations

from bench.fuzz import good, report


def test_the_good_client_cycles_split_by_the_fuzz_windows() -> None:
    """GIVEN cycles due at 0, 10, 20, 30, 40 ns, the one at 30 unanswered, and fuzz windows
    [10, 20) and [30, 41)
    WHEN split
    THEN 10, 30 and 40 are under fuzz (the window's end is outside it), 0 and 20 quiet."""
    quiet, loud = good.split_by_windows(
        [0, 10, 20, 30, 40], [5, 6, 7, None, 9], [(10, 20), (30, 41)]
    )
    assert quiet == [5, 7]
    assert loud == [6, None, 9]


def test_the_good_summary_counts_cycles_and_timeouts() -> None:
    """GIVEN three answered cycles and one timeout WHEN summarised THEN n counts the answered
    ones, cycles all four, timeouts one, and the median is of the answered ones."""
    out = good.good_summary([1000, None, 3000, 2000])
    assert (out["n"], out["cycles"], out["timeouts"]) == (3, 4, 1)
    assert out["p50_us"] == 2.0


def _result(**changes: object) -> dict:
    stats = {"n": 10, "timeouts": 0, "p50_us": 100.0, "p99_us": 200.0, "max_us": 300.0}
    result = {
        "frames": 20_000,
        "seed": 1,
        "seconds": 2.0,
        "frames_per_s": 10_000.0,
        "replies": 19_000,
        "errors": 18_000,
        "expected_silent": 1000,
        "mismatch_count": 0,
        "mismatches": [],
        "internal": 0,
        "internal_frames": [],
        "lost": 0,
        "by_kind": {"map": 20_000},
        "fuzz_rate_hz": 0.0,
        "loadavg_before": (0.5, 0.5, 0.5),
        "loadavg_after": (1.5, 0.5, 0.5),
        "cpus": 2,
        "b2_alive": True,
        "final_probe": {"welcome": True, "heading": 80.0, "mode": "avoiding"},
        "b2_log_lines": 3,
        "good_quiet": stats,
        "good_fuzzed": {**stats, "p99_us": 300.0},
        "p99_ratio": 1.5,
        "rate_hz": 100.0,
        "bursts": 2,
        "burst_s": 1.0,
        "malicious": {
            "frames": 12,
            "unanswered": 0,
            "replies": {},
            "oversized_sent": 1,
            "oversized_answered": 0,
        },
        "rss_kib": {
            "start": {"VmRSS": 1000, "VmHWM": 1000},
            "before_fuzz": {"VmRSS": 1000, "VmHWM": 1000},
            "after_fuzz": {"VmRSS": 1600, "VmHWM": 1600},
            "after_sizes": {"VmRSS": 1700, "VmHWM": 1700},
            "during_fuzz": [(0, 1000), (10_000, 1500)],
        },
    }
    result.update(changes)
    return result


def test_memory_growth_is_taken_from_the_sample_nearest_half_way() -> None:
    """GIVEN VmRSS 1000 KiB before the fuzz, 1500 KiB at frame 10000 of 20000, 1600 after the
    fuzz and 1700 after the sizes
    WHEN the growth is taken
    THEN it is 700 in all, 100 over the second half, 100 over the sizes."""
    assert report.rss_growth_kib(_result()) == {"total": 700, "second_half": 100, "sizes": 100}


def test_the_goals_fail_on_a_mismatch_a_lost_reply_or_a_slow_good_client() -> None:
    """GIVEN a clean campaign, then one with a mismatch, one with a lost fuzz reply and one with
    the good client's p99 ratio just over 2
    WHEN judged
    THEN the clean one meets every goal, and each other fails exactly its own goal."""
    assert all(met for *_, met in report.goals(_result()))
    for changes, failed in (
        ({"mismatch_count": 1}, "replies that differ from the oracle"),
        ({"lost": 1}, "replies that differ from the oracle"),
        ({"p99_ratio": report.P99_FACTOR + 1e-9}, "good client p99 fuzzed / quiet"),
    ):
        goals = report.goals(_result(**changes))
        assert [name for name, *_, met in goals if not met] == [failed]


def test_the_table_names_the_campaign_and_lists_every_mismatch() -> None:
    """GIVEN a campaign with one listed mismatch WHEN reported THEN the first line gives the
    frames, seed and rate, and the mismatch is listed at the end."""
    text = report.report(_result(mismatch_count=1, mismatches=["frame 7: got HEARTBEAT"]))
    lines = text.splitlines()
    assert lines[0].startswith("fuzz: 20000 frames (seed 1) in 2.0 s = 10000 frames/s")
    assert lines[-1] == "mismatch: frame 7: got HEARTBEAT"
