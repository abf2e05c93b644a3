"""controller_b1.failsafe: only a fresh answer to the latest DECIDE is ever used; its deadline
runs on the wall clock in real time and on the backend's clock in lockstep, where a wall-clock
stall limit still meets a dead B2."""

from __future__ import annotations

from controller_b1.failsafe import Deadline, FailsafeConfig, Pending, accept, expired
from protocol import Heading

MS = 1_000_000
REAL_TIME = Deadline(0.5)
LOCKSTEP = Deadline(0.5, stall_s=5.0)


def _heading(answers: int) -> Heading:
    return Heading(1, 0, answers, 90.0, "avoiding", 5.0)


def test_a_fresh_answer_to_the_latest_decide_is_accepted() -> None:
    pending = Pending(seq=7, sent_ns=1000 * MS)
    assert accept(_heading(7), pending, 1000 * MS + 499 * MS, 0.0, REAL_TIME)
    assert accept(_heading(7), pending, 1000 * MS + 500 * MS, 0.0, REAL_TIME)


def test_an_answer_to_an_older_decide_is_refused() -> None:
    assert not accept(_heading(6), Pending(7, 0), 1 * MS, 0.0, REAL_TIME)
    assert not accept(_heading(6), Pending(7, 0), 1 * MS, 0.0, LOCKSTEP)


def test_an_answer_older_than_the_deadline_is_refused() -> None:
    assert not accept(_heading(7), Pending(7, 0), 501 * MS, 0.0, REAL_TIME)


def test_with_nothing_pending_every_answer_is_refused() -> None:
    assert not accept(_heading(7), None, 0, 0.0, REAL_TIME)
    assert not accept(_heading(7), None, 0, 0.0, LOCKSTEP)


def test_expiry_steps_with_time() -> None:
    """GIVEN a DECIDE sent at t=0 WHEN time steps by 100 ms THEN it expires only after 500 ms."""
    pending = Pending(3, 0)
    states = [expired(pending, t * 100 * MS, 0.0, REAL_TIME) for t in range(8)]
    assert states == [False, False, False, False, False, False, True, True]
    assert not expired(None, 10**12, 0.0, REAL_TIME)


def test_in_lockstep_a_slow_answer_is_fresh_while_the_simulated_clock_stands_still() -> None:
    """GIVEN a lockstep DECIDE sent at wall 0, backend 12.3 s WHEN it is answered 800 ms later
    on the wall clock with the backend's clock unmoved THEN it is accepted (in real time the
    same answer is refused); and up to the 5 s stall limit (at 5000 ms yes, at 5001 ms no)."""
    pending = Pending(4, 0, 12.3)
    assert accept(_heading(4), pending, 800 * MS, 12.3, LOCKSTEP)
    assert not accept(_heading(4), pending, 800 * MS, 12.3, REAL_TIME)
    assert accept(_heading(4), pending, 5000 * MS, 12.3, LOCKSTEP)
    assert not accept(_heading(4), pending, 5001 * MS, 12.3, LOCKSTEP)
    assert not expired(pending, 5000 * MS, 12.3, LOCKSTEP)
    assert expired(pending, 5001 * MS, 12.3, LOCKSTEP)


def test_in_lockstep_the_deadline_counts_simulated_seconds() -> None:
    """GIVEN a lockstep DECIDE at backend 10.0 s WHEN the backend's clock moves on with no wall
    time passing THEN it expires only past 0.5 simulated seconds."""
    pending = Pending(4, 0, 10.0)
    assert not expired(pending, 0, 10.5, LOCKSTEP)
    assert accept(_heading(4), pending, 0, 10.5, LOCKSTEP)
    assert expired(pending, 0, 10.5001, LOCKSTEP)
    assert not expired(pending, 0, 10.5001, REAL_TIME)  # the wall clock alone counts there


def test_the_wall_limit_is_the_deadline_in_real_time_and_the_stall_limit_in_lockstep() -> None:
    assert (REAL_TIME.lockstep, REAL_TIME.wall_limit_s) == (False, 0.5)
    assert (LOCKSTEP.lockstep, LOCKSTEP.wall_limit_s) == (True, 5.0)
    defaults = FailsafeConfig()
    assert defaults.lockstep_stall_s == 5.0 and defaults.decide_deadline_s == 0.5
