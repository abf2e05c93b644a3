"""``auh-bench load``: each client's world, the answer checks, and a short run of 8 real client
processes against one real ``auh-b2``."""

from __future__ import annotations

import pytest

from bench import load


def test_even_clients_have_the_obstacle_on_the_left_and_odd_ones_on_the_right() -> None:
    """GIVEN the 8 clients' obstacles
    WHEN their centres and sweeps are read
    THEN even ones lie west of the track and must turn right, odd ones east and turn left, every
    obstacle is distinct, and each sweep echoes dead ahead within the 15 m range."""
    obstacles = [load.obstacle(i) for i in range(8)]
    assert [o.x_m < 0.0 for o in obstacles] == [True, False] * 4
    assert [load.turns_right(i) for i in range(8)] == [True, False] * 4
    assert len(set(obstacles)) == 8
    for i in range(8):
        ahead = load.world(i).ranges_m[0]
        assert 0.0 < ahead < load.MAX_RANGE_M


def test_wrong_side_accepts_only_a_turn_away_from_the_obstacle() -> None:
    """GIVEN headings at and around north and south
    WHEN checked for a client that must turn right and one that must turn left
    THEN only (0, 180) is right, only (180, 360) is left; north, south and blocked are wrong."""
    assert not load.wrong_side(0.001, right=True)
    assert not load.wrong_side(179.999, right=True)
    assert load.wrong_side(0.0, right=True)
    assert load.wrong_side(180.0, right=True)
    assert load.wrong_side(270.0, right=True)
    assert not load.wrong_side(180.001, right=False)
    assert load.wrong_side(45.0, right=False)
    assert load.wrong_side(None, right=False)


def test_compare_extends_the_reference_by_its_steady_answer() -> None:
    """GIVEN a reference that settles on 40 deg
    WHEN a client's sequence follows it, then deviates once beyond its end
    THEN the first comparison finds nothing and the second names the deviating cycle."""
    reference = [42.0, 41.0, 40.0]
    assert load.compare([42.0, 41.0, 40.0, 40.0, 40.0], reference) == (0, None)
    assert load.compare([42.0, 41.0, 40.0, 40.0, 316.0, 40.0], reference) == (1, 4)
    assert load.compare([None], [None]) == (0, None)


@pytest.mark.slow
def test_eight_clients_at_50_hz_get_every_reply_and_their_own_answers() -> None:
    """GIVEN one real auh-b2 and 8 client processes, half with an obstacle on the left and half
    on the right, each at 50 Hz for 3 s
    WHEN the run ends
    THEN every client sent 150 DECIDEs and got a HEADING for each, every answer turns away from
    that client's own obstacle and equals, cycle by cycle, what a lone B2 session gives for its
    frames, the steady headings differ between clients, and B2's VmRSS moved less than 5 MiB."""
    result = load.run(load.LoadOptions(clients=8, rate_hz=50.0, seconds=3.0))
    print(load.report(result))
    clients = result["per_client"]
    assert [c["decides_sent"] for c in clients] == [150] * 8
    assert [c["headings_received"] for c in clients] == [150] * 8
    assert result["lost"] == 0
    assert result["wrong_side"] == 0
    assert result["reference_mismatches"] == 0
    assert all(c["reference_steady"] for c in clients)
    assert len({c["steady_heading_deg"] for c in clients}) == 8
    assert abs(result["rss_kib"]["growth"]) < load.RSS_FLAT_KIB
