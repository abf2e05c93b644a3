"""avoider_b2.fence: the geofence from HELLO as obstacles no VFH+ heading leads through."""

from __future__ import annotations

import dataclasses

import pytest
from b2_world import decide, hello

from avoider_b2 import Avoider, Refused
from avoider_b2.fence import Fence
from protocol import float32_array

AREA = (0.0, 0.0, 50.0, 0.0, 50.0, 50.0, 0.0, 50.0)
NOGO = (20.0, 20.0, 30.0, 20.0, 30.0, 30.0, 20.0, 30.0)


def _avoider(margin_m: float = 2.0, *polygons: tuple[float, ...]) -> Avoider:
    fenced = dataclasses.replace(
        hello(safety_m=2.0),
        fence_margin_m=margin_m,
        fence_m=tuple(float32_array(p) for p in (AREA, *polygons)),
    )
    return Avoider.from_hello(fenced)


def _towards_the_edge(heading_deg: float | None) -> bool:
    return heading_deg is not None and 45.0 <= heading_deg <= 135.0


def test_without_a_fence_a_target_beyond_the_edge_is_flown_straight_at() -> None:
    reply = Avoider.from_hello(hello(safety_m=2.0)).decide(decide(47.0, 25.0, 70.0, 25.0))
    assert (reply.mode, reply.heading_deg) == ("free", 90.0)


def test_near_the_edge_no_heading_leads_out_of_the_fence() -> None:
    """GIVEN the vehicle 3 m inside the east edge, fence margin 2 m, and a target 20 m beyond
    the edge WHEN deciding THEN no eastward heading is chosen: the fence is an obstacle."""
    reply = _avoider().decide(decide(47.0, 25.0, 70.0, 25.0))
    assert reply.heading_deg is not None and not _towards_the_edge(reply.heading_deg)
    blocked = [k for k, v in enumerate(reply.masked or b"") if v]
    assert 90 in blocked and 45 in blocked and 135 in blocked


def test_a_target_along_the_edge_stays_free() -> None:
    reply = _avoider().decide(decide(47.0, 25.0, 47.0, 45.0))
    assert (reply.mode, reply.heading_deg) == ("free", 0.0)


def test_a_no_go_zone_is_an_obstacle_too() -> None:
    """GIVEN a no-go square on the straight line to the target THEN VFH+ avoids it."""
    reply = _avoider(2.0, NOGO).decide(decide(25.0, 10.0, 25.0, 40.0))
    assert reply.mode == "avoiding" and reply.heading_deg not in (None, 0.0)
    clear = _avoider(2.0).decide(decide(25.0, 10.0, 25.0, 40.0))
    assert clear.mode == "free"


def test_the_band_keeps_the_centre_inside_the_fence_line() -> None:
    """The band starts r_rs - 0.5 m beyond the fence line: VFH+'s r_rs keeps the centre 0.5 m
    inside it."""
    fence = Fence(AREA, (), margin_m=2.0, r_rs_m=3.0, cell_m=0.5)
    ii, _ = fence.cells(100 - 30, 50 - 30, 61)  # the window round (50, 25)
    xs = (ii + 0.5) * 0.5
    assert xs.min() >= 50.0 + 2.0 + 3.0 - 0.5 - 0.25
    assert fence.outside_m(53.0, 25.0) == pytest.approx(1.0)
    assert fence.outside_m(49.0, 25.0) == 0.0


def test_a_broken_fence_is_refused_with_the_reason() -> None:
    bad = dataclasses.replace(hello(), fence_margin_m=-1.0, fence_m=(float32_array(AREA),))
    with pytest.raises(Refused) as caught:
        Avoider.from_hello(bad)
    assert str(caught.value) == "HELLO.fence_m: margin_m: must be >= 0, got -1.0"
