"""controller_b1.failsafe: only a fresh answer to the latest DECIDE is ever used."""

from __future__ import annotations

from controller_b1.failsafe import Pending, accept, expired
from protocol import Heading

MS = 1_000_000


def _heading(answers: int) -> Heading:
    return Heading(1, 0, answers, 90.0, "avoiding", 5.0)


def test_a_fresh_answer_to_the_latest_decide_is_accepted() -> None:
    pending = Pending(seq=7, sent_ns=1000 * MS)
    assert accept(_heading(7), pending, 1000 * MS + 499 * MS, 0.5)
    assert accept(_heading(7), pending, 1000 * MS + 500 * MS, 0.5)


def test_an_answer_to_an_older_decide_is_refused() -> None:
    assert not accept(_heading(6), Pending(7, 0), 1 * MS, 0.5)


def test_an_answer_older_than_the_deadline_is_refused() -> None:
    assert not accept(_heading(7), Pending(7, 0), 501 * MS, 0.5)


def test_with_nothing_pending_every_answer_is_refused() -> None:
    assert not accept(_heading(7), None, 0, 0.5)


def test_expiry_steps_with_time() -> None:
    """GIVEN a DECIDE sent at t=0 WHEN time steps by 100 ms THEN it expires only after 500 ms."""
    pending = Pending(3, 0)
    states = [expired(pending, t * 100 * MS, 0.5) for t in range(8)]
    assert states == [False, False, False, False, False, False, True, True]
    assert not expired(None, 10**12, 0.5)
