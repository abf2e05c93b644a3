"""bench.load.runner and bench.load.report: a short ``auh-bench load`` run of 8 real client
processes against one real ``auh-b2``, and the goals of a result."""

from __future__ import annotations

import pytest

from bench.load import report, runner


@pytest.mark.slow
def test_eight_clients_at_50_hz_get_every_reply_and_their_own_answers() -> None:
    """GIVEN one real auh-b2 and 8 client processes, half with an obstacle on the left and half
    on the right, each at 50 Hz for 3 s
    WHEN the run ends
    THEN every client sent 150 DECIDEs and got a HEADING for each, every answer turns away from
    that client's own obstacle and equals, cycle by cycle, what a lone B2 session gives for its
    frames, the steady headings differ between clients, and B2's VmRSS moved less than 5 MiB."""
    result = runner.run(runner.LoadOptions(clients=8, rate_hz=50.0, seconds=3.0))
    print(report.report(result))
    clients = result["per_client"]
    assert [c["decides_sent"] for c in clients] == [150] * 8
    assert [c["headings_received"] for c in clients] == [150] * 8
    assert result["lost"] == 0
    assert result["wrong_side"] == 0
    assert result["reference_mismatches"] == 0
    assert all(c["reference_steady"] for c in clients)
    assert len({c["steady_heading_deg"] for c in clients}) == 8
    assert abs(result["rss_kib"]["growth"]) < report.RSS_FLAT_KIB


def test_the_goals_hold_only_with_nothing_lost_nothing_wrong_and_memory_flat() -> None:
    """GIVEN a load result with no loss, no wrong turn, no difference and 5 MiB of growth
    WHEN its goals are judged, then again with one reply lost and 5 MiB + 1 KiB of growth
    THEN every goal is met the first time (5 MiB is the limit, inclusive), and the loss and the
    memory goals fail the second time."""
    result = {"lost": 0, "wrong_side": 0, "reference_mismatches": 0}
    result["rss_kib"] = {"growth": report.RSS_FLAT_KIB}
    assert [met for *_, met in report.goals(result)] == [True, True, True, True]
    result = {**result, "lost": 1, "rss_kib": {"growth": -(report.RSS_FLAT_KIB + 1)}}
    assert [met for *_, met in report.goals(result)] == [False, True, True, False]
