"""The failsafe in a full SIL run: B2 paused (SIGSTOP) in the middle of an avoidance.

The run goes through :func:`sim.sil.run_mission` in this process, so a hook on B1's debug log
can pick the moment: the first ``mode ... -> avoid`` line. B2 stays stopped for a few of B1's
lockstep stall limits, then gets SIGCONT. B1 runs ahead of its log in lockstep, so the pause bites
at its next DECIDE of that avoidance (typically the sweep at the danger range that follows).

In lockstep the simulation waits for a slow B2, so only a B2 stopped past the wall-clock stall
limit (``failsafe.lockstep_stall_s``) makes B1 hold; the test sets that limit to 1 s, below the
ZMTP heartbeat timeout (1.5 s), so that it is the stall limit that fires.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import threading
from pathlib import Path

import numpy as np
import pytest
from silrun import leftovers

from sim import load_scenario, report, sil

pytestmark = [pytest.mark.slow, pytest.mark.wallclock]

STALL_S = 1.0
"""B1's lockstep stall limit in this run (wall seconds)."""
PAUSE_S = 3 * STALL_S
"""Wall seconds B2 stays stopped: several stall limits, so B1 holds and retries more than once."""
_AVOID = re.compile(r"auh-b1 DEBUG mode \S+ -> avoid t_s=(\d+(?:\.\d*)?)")


def _continue(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGCONT)


def test_a_paused_b2_makes_b1_hold_and_the_mission_completes_after(tmp_path: Path) -> None:
    """GIVEN paper-p2p flown with B1 at debug level
    WHEN B2 is stopped right after B1 enters avoid, and continued PAUSE_S later
    THEN the next DECIDE times out (the stall limit) and B1 holds at that very control step:
    no desired heading, the heading frozen, the speed only falling (braking within v^2 / 2a);
    after SIGCONT it resumes and completes the mission with 0 collisions, and no
    process is left."""
    paused: dict[str, float] = {}
    timers: list[threading.Timer] = []
    pids: list[int] = []

    def pause_b2_in_avoid(sup: sil.Supervisor, name: str, line: str) -> None:
        pids[:] = sup.b1.pids + sup.b2.pids
        found = _AVOID.search(line) if name == "b1" and not paused else None
        if found is None or sup.b2.pid is None:
            return
        os.kill(sup.b2.pid, signal.SIGSTOP)
        paused["t_s"] = float(found.group(1))
        timer = threading.Timer(PAUSE_S, _continue, (sup.b2.pid,))
        timers.append(timer)
        timer.start()

    b1_config = tmp_path / "b1.toml"
    b1_config.write_text(f"[failsafe]\nlockstep_stall_s = {STALL_S}\n")
    options = sil.RunOptions(
        scenario="paper-p2p",
        out_dir=tmp_path,
        log_level="debug",
        timeout_s=600.0,
        plots=False,
        b1_config=b1_config,
    )
    try:
        built = sil.run_mission(options, sil.Display(io.StringIO(), tty=False), pause_b2_in_avoid)
    finally:
        for timer in timers:
            timer.cancel()
            timer.join()
    assert "t_s" in paused, "B1 never entered avoid"
    assert built["completed"] is True
    assert built["collisions"] == 0
    assert built["holds"] >= 1 and built["timeouts"] >= 1
    b1_log = (tmp_path / "b1.log").read_text()
    assert f"in {STALL_S:g} s of wall time while the simulation waited" in b1_log

    decisions = report.read_decisions(tmp_path / "decisions.csv")
    trajectory = report.read_trajectory(tmp_path / "trajectory.csv")
    late = [i for i, m in enumerate(decisions.mode) if m == "timeout"]
    late = [i for i in late if decisions.t_s[i] >= paused["t_s"]]
    assert late, "no DECIDE timed out after B2 was stopped"
    t_timeout = float(decisions.t_s[late[0]])
    (row,) = np.flatnonzero(np.isclose(trajectory.t_s, t_timeout, atol=1e-6))
    assert trajectory.mode[row] == "hold"

    end = row
    while end + 1 < len(trajectory) and trajectory.mode[end + 1] == "hold":
        end += 1
    assert end + 1 < len(trajectory), "B1 never left hold"
    hold = slice(row, end + 1)
    assert np.isnan(trajectory.desired_heading_deg[hold]).all()
    headings = trajectory.heading_deg[hold]
    assert float(np.ptp(headings)) <= 0.01
    steps_m = np.hypot(np.diff(trajectory.x_m[hold]), np.diff(trajectory.y_m[hold]))
    assert (np.diff(steps_m) <= 2e-3).all(), "the vehicle sped up while holding"
    # A guarded decision can be asked while the vehicle moves, so the hold may end before it is
    # at rest: it must be braking all the way.
    assert steps_m[-1] < steps_m[0] or steps_m[0] == 0.0, "the vehicle did not brake"
    vehicle = load_scenario("paper-p2p").vehicle
    braking_m = vehicle.max_speed_mps**2 / (2.0 * vehicle.accel_mps2)
    assert float(steps_m.sum()) <= braking_m + 0.01

    # Back on a B2 heading only by a fresh answer: the first avoid step after the hold follows
    # the latest answered DECIDE, which was sent after the last one that timed out.
    resumed = [i for i in range(end + 1, len(trajectory)) if trajectory.mode[i] == "avoid"]
    assert resumed, "B1 never steered on a B2 heading again"
    t_resumed = float(trajectory.t_s[resumed[0]])
    answered = [
        k for k, m in enumerate(decisions.mode) if m != "timeout" and decisions.t_s[k] <= t_resumed
    ]
    timed_out = [k for k, m in enumerate(decisions.mode) if m == "timeout"]
    last_timeout_t = max(
        float(decisions.t_s[k]) for k in timed_out if decisions.t_s[k] <= t_resumed
    )
    assert float(decisions.t_s[answered[-1]]) >= last_timeout_t
    assert trajectory.desired_heading_deg[resumed[0]] == pytest.approx(
        decisions.answer_heading_deg[answered[-1]], abs=0.01
    )
    assert leftovers(tmp_path, None, pids) == []
