"""controller_b1.arcecho: where in its beam an echo came from, given the fan's other pings.

The cone ranges here are the sounder model's: the nearest return anywhere within half the beam
width of the axis, worked out exactly for a straight wall and for a post."""

from __future__ import annotations

import math

import pytest

from controller_b1.arcecho import ArcPlacer, FanPing, placed_bearing_deg

BEAM_DEG = 10.0
WALL_Y_M = 10.0


def _wall_range_m(bearing_deg: float) -> float:
    """A 10 deg cone from the origin against the wall y = 10 m (its normal due north): the
    nearest return is at the beam's edge nearest the normal."""
    off = max(0.0, abs(bearing_deg) - 0.5 * BEAM_DEG)
    return WALL_Y_M / math.cos(math.radians(off))


def _placed(pings: list[FanPing], beam_deg: float = BEAM_DEG) -> list[tuple[float, float]]:
    placer = ArcPlacer(beam_deg)
    out: list[tuple[float, float]] = []
    for ping in pings:
        out.extend(placer.push(ping))
    return out


def _axis(ping: FanPing) -> tuple[float, float]:
    assert ping.range_m is not None
    rad = math.radians(ping.bearing_deg)
    return ping.range_m * math.sin(rad), ping.range_m * math.cos(rad)


def test_a_wall_seen_obliquely_is_placed_on_the_wall_not_in_the_water_before_it() -> None:
    """GIVEN a fan at half-beam steps from 30 to 70 deg off a wall's normal
    WHEN its echoes are placed
    THEN every one the fan's inside holds lies on the wall (within 1 cm), where on the axis
    each lies 0.54-1.55 m into the water in front of it."""
    fan = [FanPing(0.1 * k, 0.0, 0.0, b, _wall_range_m(b)) for k, b in enumerate(range(30, 75, 5))]
    placed = _placed(fan)
    assert len(placed) == len(fan) - 1  # the last waits for its successor
    inside = placed[1:]  # the first has no predecessor, and its successor is farther
    assert all(abs(y - WALL_Y_M) < 0.01 for _, y in inside)
    water = [WALL_Y_M - _axis(p)[1] for p in fan[1:-1]]
    assert min(water) == pytest.approx(0.54, abs=0.01)
    assert max(water) == pytest.approx(1.55, abs=0.01)


def test_a_post_is_drawn_as_half_the_arc_the_axes_draw() -> None:
    """GIVEN a post 8 m off at 20 deg and a fan from 0 to 40 deg at 5 deg steps (three cones
    hold the post; the others meet nothing within the range)
    WHEN the echoes are placed
    THEN they spread over 17.5-22.5 deg, half the axes' 15-25 deg, and the middle one lies on
    the post."""
    fan = [
        FanPing(0.1 * k, 0.0, 0.0, float(b), 8.0 if abs(b - 20) <= 5 else None)
        for k, b in enumerate(range(0, 45, 5))
    ]
    placed = _placed(fan)
    bearings = sorted(math.degrees(math.atan2(x, y)) for x, y in placed)
    assert bearings == pytest.approx([17.5, 20.0, 22.5], abs=1e-6)


def test_an_exact_ray_is_placed_on_its_axis_at_once() -> None:
    placer = ArcPlacer(0.0)
    ping = FanPing(0.0, 1.0, 2.0, 90.0, 5.0)
    assert placer.push(ping) == [pytest.approx((6.0, 2.0))]
    assert placer.push(FanPing(0.1, 1.0, 2.0, 95.0, None)) == []


def test_pings_from_another_station_or_long_after_are_not_neighbours() -> None:
    """GIVEN two echoes 5 deg apart whose ranges differ (the second farther: it moves the
    first's echo 2.5 deg off the axis when both come from one fan)
    THEN the first stays on its axis when the second was taken 0.5 m away or 3 s later."""
    first = FanPing(0.0, 0.0, 0.0, 40.0, _wall_range_m(40.0))

    def first_placed(second: FanPing) -> float:
        placer = ArcPlacer(BEAM_DEG)
        placer.push(first)
        (point,) = placer.push(second)
        return math.degrees(math.atan2(*point))

    assert first_placed(FanPing(0.1, 0.1, 0.0, 45.0, _wall_range_m(45.0))) == pytest.approx(37.5)
    assert first_placed(FanPing(0.1, 0.5, 0.0, 45.0, _wall_range_m(45.0))) == pytest.approx(40.0)
    assert first_placed(FanPing(3.0, 0.0, 0.0, 45.0, _wall_range_m(45.0))) == pytest.approx(40.0)


def test_ranges_within_the_noise_say_nothing_and_contradicting_neighbours_leave_the_axis() -> None:
    ping = FanPing(0.0, 0.0, 0.0, 0.0, 8.0)
    noisy = (FanPing(0.1, 0.0, 0.0, 5.0, 8.1), FanPing(0.2, 0.0, 0.0, -5.0, 7.9))
    assert placed_bearing_deg(ping, noisy, BEAM_DEG) == 0.0
    # Both neighbours half a beam off met nothing: only the axis, where their cones meet, is left.
    clear = (FanPing(0.1, 0.0, 0.0, 5.0, None), FanPing(0.2, 0.0, 0.0, -5.0, None))
    assert placed_bearing_deg(ping, clear, BEAM_DEG) == 0.0
    # 3 deg off either side and clear: no bearing is left (noise, or a moving target), so the
    # axis, as a lone ping.
    both = (FanPing(0.1, 0.0, 0.0, 3.0, None), FanPing(0.2, 0.0, 0.0, -3.0, None))
    assert placed_bearing_deg(ping, both, BEAM_DEG) == 0.0
    # 3 deg apart (a finer fan): the clear neighbour leaves -5 .. -2 deg, whose middle it is.
    fine = (FanPing(0.1, 0.0, 0.0, 3.0, None),)
    assert placed_bearing_deg(ping, fine, BEAM_DEG) == pytest.approx(-3.5)


def test_a_negative_beam_width_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="beam_width_deg: must be >= 0, got -1"):
        ArcPlacer(-1.0)
