"""controller_b1.session: HELLO and HEARTBEAT timing and what WELCOME and ERROR mean, with time
stepped by hand."""

from __future__ import annotations

import pytest

from controller_b1.failsafe import Pending
from controller_b1.pilot import Mode
from controller_b1.session import SessionSchedule, refuses, resweep_on_welcome
from protocol import Error

S = 1_000_000_000


def test_hellos_go_out_once_per_period_and_the_waiting_line_every_ten() -> None:
    """GIVEN a 1 s HELLO period WHEN asked every 0.5 s for 25 s THEN a HELLO is due every 1 s
    (the boundary counts) and the waiting line every 10 s, starting with the first."""
    schedule = SessionSchedule(S)
    hellos, lines = [], []
    for k in range(1, 51):
        now = k * S // 2
        if schedule.hello_due(now):
            hellos.append(now)
            if schedule.waiting_log_due(now):
                lines.append(now)
    assert hellos == [k * S for k in range(1, 26)]
    assert lines == [1 * S, 11 * S, 21 * S]


def test_heartbeats_go_out_every_second() -> None:
    schedule = SessionSchedule(S)
    due = [k for k in range(1, 40) if schedule.heartbeat_due(k * S // 10)]
    assert due == [10, 20, 30]
    assert not schedule.heartbeat_due(4 * S - 1)


@pytest.mark.parametrize("mode", list(Mode))
def test_only_a_later_welcome_in_a_mode_that_needs_b2s_grid_sweeps_afresh(mode: Mode) -> None:
    assert not resweep_on_welcome(False, mode)
    needs_grid = mode in (Mode.HOLD, Mode.SWEEP, Mode.BLOCKED, Mode.AVOID)
    assert resweep_on_welcome(True, mode) is needs_grid


def test_only_an_error_answering_the_decide_in_flight_refuses_it() -> None:
    error = Error(9, 0, 7, "bad_value", "")
    assert refuses(error, Pending(7, 0))
    assert not refuses(error, Pending(8, 0))
    assert not refuses(error, None)
    assert not refuses(Error(9, 0, None, "no_session", ""), Pending(7, 0))
