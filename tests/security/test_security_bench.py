"""auh-bench latency's CURVE pair: the decision over CURVE against a real auh-b2, in a short
smoke run. Only structure and counts are asserted, never a time."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from bench import latency, procs, stats

pytestmark = [pytest.mark.security, pytest.mark.slow]

SMOKE = latency.LatencyOptions(seconds=0.5, rate_hz=100.0, closed_seconds=0.2, warmup=10)


def test_the_curve_decision_pair_answers_every_cycle_with_headings(tmp_path: Path) -> None:
    """GIVEN keys made for the run and a CURVE auh-b2 allowing the bench client's key
    WHEN the decision_curve pair runs 50 cycles at 100 Hz
    THEN every cycle is answered by a HEADING, the statistics are complete and ordered, and
    the overhead against a plaintext section is the difference of their percentiles."""
    plan = procs.pin_plan("same", os.sched_getaffinity(0))
    raw = latency.run_pair("decision_curve", plan, SMOKE, tmp_path)
    section = latency.section(raw, SMOKE)
    assert section["timeouts"] == 0
    assert section["n"] == section["cycles"] == 50
    assert sum(section["modes"].values()) >= section["n"]
    figures = [section[key] for key in stats.STAT_KEYS[1:]]
    assert figures == sorted(figures)
    assert (tmp_path / "keys/b1/b1.key_secret").stat().st_mode & 0o777 == 0o600
    plain = {**section, "p50_us": 1.0, "p90_us": 2.0, "p99_us": 3.0}
    overhead = latency.curve_overhead({"decision": plain, "decision_curve": section})
    assert overhead == {
        "p50_us": section["p50_us"] - 1.0,
        "p90_us": section["p90_us"] - 2.0,
        "p99_us": section["p99_us"] - 3.0,
    }
