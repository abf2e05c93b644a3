"""auh-bench latency: the floor pairs and the whole benchmark, in short smoke runs.

Only structure and counts are asserted, never a time.
"""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path

import pytest

from bench import cli as bench
from bench import echo, latency, procs, stats

SMOKE = latency.LatencyOptions(seconds=1.0, rate_hz=200.0, closed_seconds=0.2, warmup=20)
SECTIONS = ("raw_tcp", "zmq_echo", "decision")


def assert_section(section: dict, options: latency.LatencyOptions) -> None:
    """Every statistic is there, the counts add up and the percentiles are ordered."""
    assert set(stats.STAT_KEYS) <= set(section)
    assert section["cycles"] == round(options.rate_hz * options.seconds)
    assert section["n"] + section["timeouts"] == section["cycles"]
    figures = [section[key] for key in stats.STAT_KEYS[1:]]
    assert figures == sorted(figures)
    assert section["closed_loop_cycles"] >= 1
    assert section["closed_loop_cycles_per_s"] > 0.0


def test_frames_cross_a_socket_pair_with_their_length_prefix() -> None:
    """GIVEN a 3000-byte and a 5-byte frame written with the raw floor's prefix
    WHEN read back one frame at a time into a small buffer
    THEN each comes back whole (the buffer grows), and the end of stream reads None."""
    left, right = socket.socketpair()
    with left, right:
        for body in (bytes(range(256)) * 11 + b"x" * 184, b"hello"):
            left.sendall(echo.PREFIX.pack(len(body)) + body)
        left.shutdown(socket.SHUT_WR)
        buffer = bytearray(16)
        assert echo.recv_frame(right, buffer) == 4 + 3000
        assert bytes(buffer[4:260]) == bytes(range(256))
        assert echo.recv_frame(right, buffer) == 4 + 5
        assert bytes(buffer[4:9]) == b"hello"
        assert echo.recv_frame(right, buffer) is None


@pytest.mark.parametrize("kind", ["raw", "zmq"])
def test_floor_pair_answers_every_cycle_on_the_pinned_cpu(kind: str, tmp_path: Path) -> None:
    """GIVEN the raw or zmq echo pair pinned to one CPU
    WHEN run 200 cycles open loop at 200 Hz and 0.2 s closed loop
    THEN every cycle is answered, the statistics are complete and ordered, and the client ran
    on the planned CPU."""
    plan = procs.pin_plan("same", os.sched_getaffinity(0))
    section = latency.section(latency.run_pair(kind, plan, SMOKE, tmp_path), SMOKE)
    assert_section(section, SMOKE)
    assert section["timeouts"] == 0
    assert section["client_cpus"] == sorted(plan.client or ())
    assert section["payload_bytes"] == 1747  # v2: the sweep's bearings as a start and a step
    assert section["client_cpu_per_cycle_us"] > 0.0 and section["server_cpu_per_cycle_us"] >= 0.0


@pytest.mark.slow
def test_latency_command_writes_every_section_ratio_and_context(tmp_path: Path) -> None:
    """GIVEN auh-bench latency with a real auh-b2, 1 s at 200 Hz per pair, --pin same
    WHEN run with --json
    THEN the JSON has the three sections with complete ordered statistics whose counts add
    up, the four ratios, and the context with the pinning used; the decision answered with
    HEADINGs and says how long B1's sending and B2's stages took."""
    out = tmp_path / "latency.json"
    argv = ["latency", "--seconds", "1", "--rate", "200", "--closed-seconds", "0.2"]
    argv += ["--warmup", "20", "--pin", "same", "--json", str(out)]
    assert bench.main(argv) == 0
    result = json.loads(out.read_text())
    assert set(result) == {*SECTIONS, "ratios", "context"}
    for name in SECTIONS:
        assert_section(result[name], SMOKE)
    decision = result["decision"]
    assert sum(decision["modes"].values()) >= decision["n"]
    assert decision["b1_send_p50_us"] > 0.0 and decision["b2_compute_p50_us"] > 0.0
    assert set(result["ratios"]) == {
        "decision/raw_tcp_p50",
        "decision/raw_tcp_p99",
        "decision/zmq_echo_p50",
        "decision/zmq_echo_p99",
    }
    assert all(value > 0.0 for value in result["ratios"].values())
    assert result["context"]["pinning"]["mode"] == "same"
    assert (
        result["context"]["pinning"]["server_cpus"] == result["context"]["pinning"]["client_cpus"]
    )


def test_the_goals_are_ratios_to_the_same_runs_zmq_echo() -> None:
    """GIVEN zmq_echo at p50 200 us and p99 1000 us WHEN the decision takes 300 / 2000 us, then
    301 / 2001 us THEN the ratio goals (1.5x p50, 2x p99) are met exactly at their limits and
    missed just beyond; the long-term p50 + 40 us goal is missed either way."""
    echo = {"p50_us": 200.0, "p99_us": 1000.0}

    def met(p50: float, p99: float) -> list[bool]:
        decision = {"p50_us": p50, "p99_us": p99, "p999_us": 900.0}
        return [ok for *_, ok in latency.goals({"decision": decision, "zmq_echo": echo})]

    assert met(300.0, 2000.0) == [True, True, False, True]
    assert met(301.0, 2001.0) == [False, False, False, True]
