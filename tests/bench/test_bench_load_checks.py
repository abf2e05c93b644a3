"""bench.load.checks: the side each answer must turn to, the lone-session reference, and one
client's row of the result."""

from __future__ import annotations

import pytest

from bench.load import checks


def test_wrong_side_accepts_only_a_turn_away_from_the_obstacle() -> None:
    """GIVEN headings at and around north and south
    WHEN checked for a client that must turn right and one that must turn left
    THEN only (0, 180) is right, only (180, 360) is left; north, south and blocked are wrong."""
    assert not checks.wrong_side(0.001, right=True)
    assert not checks.wrong_side(179.999, right=True)
    assert checks.wrong_side(0.0, right=True)
    assert checks.wrong_side(180.0, right=True)
    assert checks.wrong_side(270.0, right=True)
    assert not checks.wrong_side(180.001, right=False)
    assert not checks.wrong_side(359.999, right=False)
    assert checks.wrong_side(0.0, right=False)
    assert checks.wrong_side(180.0, right=False)
    assert checks.wrong_side(45.0, right=False)
    assert checks.wrong_side(None, right=False)


def test_compare_extends_the_reference_by_its_steady_answer() -> None:
    """GIVEN a reference that settles on 40 deg
    WHEN a client's sequence follows it, then deviates once beyond its end
    THEN the first comparison finds nothing and the second names the deviating cycle."""
    reference = [42.0, 41.0, 40.0]
    assert checks.compare([42.0, 41.0, 40.0, 40.0, 40.0], reference) == (0, None)
    assert checks.compare([42.0, 41.0, 40.0, 40.0, 316.0, 40.0], reference) == (1, 4)
    assert checks.compare([None], [None]) == (0, None)
    assert checks.compare([None, 40.0], [40.0]) == (1, 0)


def test_compare_takes_headings_either_side_of_north_as_one_answer() -> None:
    """GIVEN a reference of 0 deg WHEN a client answers a hair west of north, then 1 deg east
    THEN the first is the same answer and the second is not."""
    assert checks.compare([360.0 - 1e-7], [0.0]) == (0, None)
    assert checks.compare([1.0], [0.0]) == (1, 0)


def test_the_reference_session_turns_every_client_away_from_its_own_obstacle() -> None:
    """GIVEN clients 0 (obstacle on the left) and 1 (on the right)
    WHEN one in-process B2 session serves each client's frames
    THEN every answer is a heading, client 0's turn right and client 1's left, and each settles
    on one steady heading over the last quarter."""
    for index, right in ((0, True), (1, False)):
        headings = checks.reference_headings(index)
        assert len(headings) == checks.REFERENCE_CYCLES
        assert not any(checks.wrong_side(h, right) for h in headings), index
        assert len(set(headings[-checks.REFERENCE_CYCLES // 4 :])) == 1, index


def test_a_client_row_counts_its_losses_wrong_turns_and_reference_differences() -> None:
    """GIVEN client 0 (must turn right) that sent 4 DECIDEs, got 3 HEADINGs, one of them
    turning left, against a reference steady at 40 deg
    WHEN its row is made
    THEN it has 1 lost, 2 wrong (the left turn and the lost cycle), 2 differences from the
    reference starting at cycle 2, and its latency figures."""
    raw = {
        "index": 0,
        "decides_sent": 4,
        "headings_received": 3,
        "lost_cycles": [3],
        "timeouts": 1,
        "late_starts": 0,
        "unsent": 0,
        "latencies_ns": [1000, 2000, 3000],
        "headings": [40.0, 40.0, 300.0, None],
    }
    row = checks.client_figures(raw, [40.0] * checks.REFERENCE_CYCLES)
    assert row["must_turn"] == "right"
    assert row["reference_steady"] is True
    assert row["steady_heading_deg"] == 40.0
    assert row["lost"] == 1
    assert row["wrong_side"] == 2
    assert (row["reference_mismatches"], row["first_mismatch"]) == (2, 2)
    assert row["p50_us"] == pytest.approx(2.0)
    assert row["max_us"] == pytest.approx(3.0)
    assert "n" not in row
