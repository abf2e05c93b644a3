"""B1 killed mid-mission and restarted: it resumes from its persisted progress."""

from __future__ import annotations

import re
import signal
from pathlib import Path

import pytest
from faultrun import b1_argv, run_b1

from controller_b1 import progress
from sim import processes
from sim.processes import LoggedProcess

pytestmark = [pytest.mark.fault, pytest.mark.slow, pytest.mark.wallclock]

WAYPOINT_TIMEOUT_S = 300.0
"""For B1 to reach the waypoint it is killed at (lockstep: seconds, once B2 is warm)."""


def _kill_after_waypoint(endpoint: str, state: Path, telemetry: Path, index: int) -> None:
    """Fly paper-case1 with a real auh-b1 and SIGKILL it (no clean exit) once it has logged
    reaching waypoint ``index``."""
    telemetry.mkdir(parents=True)
    argv = b1_argv(endpoint, telemetry, "--scenario", "paper-case1", "--state-dir", str(state))
    with LoggedProcess(argv, telemetry / "b1.log") as b1:
        b1.wait_for(f"waypoint {index} reached", WAYPOINT_TIMEOUT_S)
        processes.send(b1.proc, signal.SIGKILL, group=True)
        assert b1.proc.wait(10.0) == -signal.SIGKILL


def test_a_killed_b1_resumes_where_it_was(b2_endpoint: str, tmp_path: Path) -> None:
    """GIVEN B1 SIGKILLed just after reaching waypoint 5 of paper-case1
    WHEN it is started again on the same state directory
    THEN it resumes at the waypoint it was on: none skipped, none before it flown again, and
    the mission completes with 0 collisions."""
    state = tmp_path / "state"
    _kill_after_waypoint(b2_endpoint, state, tmp_path / "first", 5)
    record = (state / progress.FILE_NAME).read_bytes()
    saved_index = int(re.search(rb'"index": (\d+)', record).group(1))  # type: ignore[union-attr]
    assert saved_index >= 6
    run = run_b1(
        b2_endpoint, tmp_path / "second", "--scenario", "paper-case1", "--state-dir", str(state)
    )
    assert run.returncode == 0, run.log[-2000:]
    assert f"resuming the mission at waypoint {saved_index + 1}/" in run.log
    # The lanes only: revisit and escape waypoints are logged as "revisit waypoint N ...".
    events = [int(i) for i in re.findall(r"INFO waypoint (\d+) (?:reached|attempted)", run.log)]
    assert events[0] == saved_index
    assert events == list(range(saved_index, len(run.mission["waypoints"])))
    mission = run.mission
    assert mission["completed"] is True and mission["resumed_at"] == saved_index
    assert sorted(mission["reached"] + mission["attempted_indices"]) == list(
        range(len(mission["waypoints"]))
    )
    assert run.truth["collisions"] == 0


def test_a_corrupt_record_is_refused_until_the_user_asks_to_start_over(
    b2_endpoint: str, tmp_path: Path
) -> None:
    state = tmp_path / "state"
    state.mkdir()
    (state / progress.FILE_NAME).write_text('{"format": "auh-b1-progress", "version": 1, "mis')
    refused = run_b1(
        b2_endpoint, tmp_path / "t1", "--scenario", "paper-p2p", "--state-dir", str(state)
    )
    assert refused.returncode == 2
    assert "mission progress refused: " in refused.log
    assert "progress.json: corrupt progress record" in refused.log
    fresh = run_b1(
        b2_endpoint,
        tmp_path / "t2",
        "--scenario",
        "paper-p2p",
        "--state-dir",
        str(state),
        "--fresh",
    )
    assert fresh.returncode == 0, fresh.log[-2000:]
    assert "starting the mission over (--fresh)" in fresh.log
    assert fresh.mission["completed"] is True and fresh.mission["resumed_at"] is None
