"""controller_b1.summary: the status line's timing and number, and the mission summary."""

from __future__ import annotations

import re

from controller_b1.mission import Mission, MissionConfig
from controller_b1.summary import LoopStats, StatusLine, status_waypoint

WAYPOINTS = ((0.0, 10.0), (10.0, 10.0))


def test_the_status_line_is_due_every_period_and_on_every_forced_event() -> None:
    line = StatusLine(30.0)
    due = [t for t in (0.0, 10.0, 29.9, 30.0, 45.0, 59.9, 60.0) if line.due(t)]
    assert due == [0.0, 30.0, 60.0]
    assert line.due(61.0, force=True) and not line.due(90.0) and line.due(91.0)


def test_the_status_line_keeps_the_text_auh_sil_parses() -> None:
    text = StatusLine.TEXT % (3, 17, "cruise", 123.44)
    assert text == "progress waypoint=3/17 mode=cruise t_s=123.4"
    assert re.fullmatch(r"progress waypoint=(\d+)/(\d+) mode=(\w+) t_s=([\d.]+)", text)


def test_the_status_waypoint_is_the_one_flown_to_and_the_total_once_done() -> None:
    mission = Mission(WAYPOINTS, (0.0, 0.0), 0.8, MissionConfig())
    assert status_waypoint(mission) == 1
    mission.update(1.0, 0.0, 10.0)
    assert status_waypoint(mission) == 2
    mission.update(2.0, 10.0, 10.0)
    assert mission.done and status_waypoint(mission) == 2


def test_loop_stats_start_at_zero() -> None:
    stats = LoopStats()
    assert (stats.steps, stats.decisions, stats.holds, stats.rtts_us) == (0, 0, 0, [])
