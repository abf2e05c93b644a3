"""auh-sil's supervision with the real processes: Ctrl-C and SIGTERM, a crash of B1, a crash of
B2 (restarted on the same port), and the timeout. After each, nothing of the run is left.

The orchestrator runs as its own process here, as a user runs it; the test reads its log as it
grows to pick the moment, and always stops it (and so its children) at the end.
"""

from __future__ import annotations

import json
import os
import re
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from silrun import leftovers, sil_command

from sim.processes import ChildError, LoggedProcess

pytestmark = [pytest.mark.slow, pytest.mark.wallclock]

WAIT_S = 300.0
"""How long to wait for a line (B2's start on a cold numba cache takes tens of seconds)."""


class LiveSil:
    """``auh-sil run`` in progress, its output logged to a file that is read as it grows."""

    def __init__(self, args: list[str], work: Path, timeout_s: float = 600.0) -> None:
        self.out_dir = work / "run"
        self.sil = LoggedProcess(sil_command(args, self.out_dir, timeout_s), work / "auh-sil.log")
        self.proc = self.sil.proc

    def wait_for(self, pattern: str, wait_s: float = WAIT_S) -> re.Match[str]:
        try:
            return self.sil.wait_for(pattern, wait_s)
        except ChildError as exc:
            pytest.fail(f"no line matching {pattern!r}: {exc}")

    def finish(self, wait_s: float = WAIT_S) -> int:
        return self.proc.wait(wait_s)

    @property
    def text(self) -> str:
        return self.sil.log()

    def pids(self, child: str) -> list[int]:
        return [int(p) for p in re.findall(rf"^auh-sil {child} pid=(\d+)$", self.text, re.M)]

    @property
    def endpoint(self) -> str | None:
        found = re.search(r"b2 on (tcp://[\d.]+:\d+),", self.text)
        return found.group(1) if found else None

    def close(self) -> None:
        self.sil.stop()


Start = Callable[..., LiveSil]


@pytest.fixture
def live(tmp_path: Path, terminal_sigint: None) -> Iterator[Start]:
    """``live(*args, timeout_s=...)`` starts auh-sil, with SIGINT at its default as from a
    terminal; every one started is stopped at the end."""
    started: list[LiveSil] = []

    def start(*args: str, timeout_s: float = 600.0) -> LiveSil:
        run = LiveSil(list(args), tmp_path, timeout_s)
        started.append(run)
        return run

    yield start
    for run in started:
        run.close()


def assert_nothing_left(run: LiveSil) -> None:
    pids = run.pids("b1") + run.pids("b2")
    assert leftovers(run.out_dir, run.endpoint, pids) == []


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_stopping_auh_sil_stops_both_processes(live: Start, signum: int) -> None:
    """GIVEN a mission in flight WHEN auh-sil gets Ctrl-C (SIGINT) or SIGTERM THEN it exits
    128 + the signal, saying both processes are stopped, and neither is left."""
    run = live("paper-case2")
    run.wait_for(r"^auh-sil progress ")
    run.proc.send_signal(signum)
    assert run.finish() == 128 + signum
    assert "both processes stopped" in run.text
    assert run.pids("b1") and run.pids("b2")
    assert_nothing_left(run)


def test_a_crashed_b1_fails_the_run_with_its_last_lines(live: Start) -> None:
    """GIVEN a mission in flight WHEN B1 is killed THEN auh-sil exits 1, showing that B1 was
    killed and B1's last log lines, and B2 is not left running."""
    run = live("paper-case2")
    run.wait_for(r"^auh-sil progress ")
    (b1,) = run.pids("b1")
    os.kill(b1, signal.SIGKILL)
    assert run.finish() == 1
    assert "auh-sil error: b1: killed by SIGKILL; its last lines:" in run.text
    assert re.search(r"^    auh-b1 INFO ", run.text, re.M)
    assert not (run.out_dir / "report.json").exists()
    assert_nothing_left(run)


def test_a_crashed_b2_is_restarted_on_the_same_port_and_the_mission_completes(
    live: Start,
) -> None:
    """GIVEN paper-p2p in flight WHEN B2 is killed THEN auh-sil starts it again on the same
    endpoint, B1 carries on, the mission completes with 0 collisions, and the report counts
    one restart."""
    run = live("paper-p2p")
    run.wait_for(r"^auh-sil progress ")
    (first_b2,) = run.pids("b2")
    os.kill(first_b2, signal.SIGKILL)
    assert run.finish() == 0, run.text
    assert "b2 killed by SIGKILL while b1 runs: restart 1 on the same port" in run.text
    assert len(run.pids("b2")) == 2
    result = json.loads((run.out_dir / "report.json").read_text())
    assert result["b2_restarts"] == 1
    assert result["completed"] is True and result["collisions"] == 0
    b2_log = (run.out_dir / "b2.log").read_text()
    ready = [line for line in b2_log.splitlines() if "READY" in line]
    assert len(ready) == 2 and all(run.endpoint and run.endpoint in line for line in ready)
    assert_nothing_left(run)


def test_the_timeout_stops_the_run(live: Start) -> None:
    """GIVEN a realtime mission (hundreds of wall seconds) and a 10 s timeout WHEN the timeout
    passes THEN auh-sil exits 3 naming it, and nothing is left."""
    run = live("paper-case2", "--realtime", timeout_s=10.0)
    assert run.finish() == 3
    assert "the run took longer than 10 s; both processes stopped" in run.text
    assert_nothing_left(run)


def test_a_killed_auh_sil_takes_its_children_with_it(live: Start) -> None:
    """GIVEN a mission in flight WHEN auh-sil itself is killed (SIGKILL: no handler, no finally
    runs) THEN the kernel's parent-death signal stops B1 and B2 all the same."""
    run = live("paper-case2")
    run.wait_for(r"^auh-sil progress ")
    run.proc.kill()
    run.finish()
    pids = run.pids("b1") + run.pids("b2")
    assert len(pids) == 2
    for _ in range(300):
        if not leftovers(run.out_dir, run.endpoint, pids):
            break
        time.sleep(0.1)
    assert leftovers(run.out_dir, run.endpoint, pids) == []
