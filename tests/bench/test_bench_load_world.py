"""bench.load.world: each load client's obstacle and the frames it sends."""

from __future__ import annotations

import math

import pytest

from bench.load import world
from bench.payload import MAX_RANGE_M
from protocol import Decide, Hello, no_echo_m


def test_even_clients_have_the_obstacle_on_the_left_and_odd_ones_on_the_right() -> None:
    """GIVEN the 8 clients' obstacles
    WHEN their centres and sweeps are read
    THEN even ones lie west of the track and must turn right, odd ones east and turn left, every
    obstacle is distinct, and each sweep echoes dead ahead within the 15 m range."""
    obstacles = [world.obstacle(i) for i in range(8)]
    assert [o.x_m < 0.0 for o in obstacles] == [True, False] * 4
    assert [world.turns_right(i) for i in range(8)] == [True, False] * 4
    assert len(set(obstacles)) == 8
    for i in range(8):
        ahead = world.world(i).ranges_m[0]
        assert 0.0 < ahead < MAX_RANGE_M


def test_a_sweep_sees_the_near_side_of_the_obstacle_and_nothing_past_its_edges() -> None:
    """GIVEN an obstacle of radius 2 m centred 7 m north on the track (edges at +-16.6 deg)
    WHEN ranges are taken at north, 10 deg either side, 30 deg and due south
    THEN north reads 5 m (centre minus radius), 10 deg either side read the same range between
    5 m and the 6.7 m tangent length, and 30 deg and south read the no-echo value."""
    ob = world.Obstacle(0.0, 7.0, 2.0)
    north, right, left, wide, south = world.sweep_ranges_m(ob, [0.0, 10.0, 350.0, 30.0, 180.0])
    assert north == pytest.approx(5.0, abs=1e-12)
    assert right == pytest.approx(left, abs=1e-9)
    assert 5.0 < right < math.sqrt(7.0**2 - 2.0**2)
    assert wide == south == no_echo_m(MAX_RANGE_M)


def test_a_client_greets_and_decides_as_the_latency_payload_does_under_its_own_name() -> None:
    """GIVEN client 3's world
    WHEN it builds its HELLO, RANGES and DECIDE
    THEN the HELLO carries Table 1's geometry and the name load-3, the DECIDE aims 20 m north
    from the origin, and the RANGES carries its 360 bearings and ranges."""
    w = world.world(3)
    hello = w.hello(1)
    assert isinstance(hello, Hello)
    assert (hello.client, hello.vehicle_radius_m, hello.sonar_max_range_m) == ("load-3", 1.0, 15.0)
    decide = w.decide(5)
    assert isinstance(decide, Decide)
    assert (decide.seq, decide.target_x_m, decide.target_y_m) == (5, 0.0, 20.0)
    ranges = w.ranges(4)
    assert len(ranges.bearings_deg) == len(ranges.ranges_m) == 360
    assert ranges.max_range_m == MAX_RANGE_M
