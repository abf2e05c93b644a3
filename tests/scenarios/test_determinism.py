"""Determinism of a full SIL run: the same scenario and seed give the same bytes, whatever the
host's load. In lockstep the simulation waits for B2 (for its WELCOME before the first step, and
for each answer, on the simulated clock), so neither a slow start nor a slow answer shows."""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import threading
from collections.abc import Callable
from pathlib import Path

import pytest
from silrun import SilRun, leftovers

from sim import load_scenario, report, sil

pytestmark = pytest.mark.slow

STOP_S = 1.0
"""Wall seconds B2 stays stopped: twice the real-time deadline, below the 1.5 s ZMTP heartbeat
timeout (after which the connection would drop, which B1 meets as a dead B2)."""
_AVOID = re.compile(r"auh-b1 DEBUG mode \S+ -> avoid ")


def test_the_same_scenario_and_seed_give_a_byte_identical_trajectory(
    flights: Callable[..., SilRun],
) -> None:
    """GIVEN paper-p2p flown with its own seed, and again with that seed given explicitly
    WHEN the two trajectory.csv files are compared
    THEN they are byte for byte the same (and so are the decisions' poses and answers), and
    both start flying at their first recorded step (no hold while waiting for B2)."""
    seed = load_scenario("paper-p2p").seed
    assert seed is not None
    first = flights("paper-p2p")
    second = flights("paper-p2p", seed=seed)
    assert first.report["seed"] == second.report["seed"] == seed
    one = (first.out_dir / "trajectory.csv").read_bytes()
    two = (second.out_dir / "trajectory.csv").read_bytes()
    assert one.count(b"\n") > 100
    assert one == two
    assert first.trajectory().mode[0] == "cruise"
    a, b = first.decisions(), second.decisions()
    assert a.mode == b.mode
    assert (a.answer_heading_deg.tobytes(), a.x_m.tobytes()) == (
        b.answer_heading_deg.tobytes(),
        b.x_m.tobytes(),
    )


def _continue(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGCONT)


def test_a_b2_stopped_during_a_decision_changes_nothing(
    flights: Callable[..., SilRun], tmp_path: Path
) -> None:
    """GIVEN paper-p2p flown undisturbed WHEN it is flown again with B2 stopped (SIGSTOP) for
    1 s as B1 enters its first avoidance, so that B1's next DECIDE waits past the 500 ms
    real-time deadline THEN no DECIDE timed out, no hold, and trajectory.csv is byte for byte
    the undisturbed one."""
    stopped: list[int] = []
    timers: list[threading.Timer] = []
    pids: list[int] = []

    def stop_b2_in_avoid(sup: sil.Supervisor, name: str, line: str) -> None:
        pids[:] = sup.b1.pids + sup.b2.pids
        if stopped or name != "b1" or not _AVOID.search(line) or sup.b2.pid is None:
            return
        os.kill(sup.b2.pid, signal.SIGSTOP)
        stopped.append(sup.b2.pid)
        timer = threading.Timer(STOP_S, _continue, (sup.b2.pid,))
        timers.append(timer)
        timer.start()

    options = sil.RunOptions(
        scenario="paper-p2p", out_dir=tmp_path, log_level="debug", timeout_s=300.0, plots=False
    )
    try:
        built = sil.run_mission(options, sil.Display(io.StringIO(), tty=False), stop_b2_in_avoid)
    finally:
        for timer in timers:
            timer.cancel()
            timer.join()
        for pid in stopped:
            _continue(pid)
    assert stopped, "B1 never entered avoid"
    assert built["completed"] is True and built["b2_restarts"] == 0
    assert built["timeouts"] == 0 and built["holds"] == 0
    decisions = report.read_decisions(tmp_path / "decisions.csv")
    assert max(decisions.rtt_us) > 500_000, "the stop never held up a decision"
    undisturbed = (flights("paper-p2p").out_dir / "trajectory.csv").read_bytes()
    assert (tmp_path / "trajectory.csv").read_bytes() == undisturbed
    assert leftovers(tmp_path, None, pids) == []
