"""controller_b1.geo: the angle convention (degrees clockwise from north, in [0, 360)) at the
wrap-around, where bearing code breaks."""

from __future__ import annotations

import math

import pytest

from controller_b1.geo import bearing_deg, bearing_vector, distance_m, signed_diff_deg, wrap_deg


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [(0.0, 0.0), (360.0, 0.0), (-90.0, 270.0), (725.0, 5.0), (-1e-18, 0.0), (359.5, 359.5)],
)
def test_wrap_folds_into_zero_to_360(angle: float, wrapped: float) -> None:
    """GIVEN angles on, past and just below the wrap WHEN folded THEN they land in [0, 360)."""
    assert wrap_deg(angle) == wrapped


@pytest.mark.parametrize(
    ("to", "frm", "diff"),
    [(10.0, 350.0, 20.0), (350.0, 10.0, -20.0), (180.0, 0.0, 180.0), (0.0, 180.0, 180.0)],
)
def test_signed_diff_is_the_shortest_turn(to: float, frm: float, diff: float) -> None:
    """GIVEN two headings across north, or opposite WHEN differenced THEN the turn is the short
    way round, positive clockwise, and a half turn is +180 (the interval is (-180, 180])."""
    assert signed_diff_deg(to, frm) == diff


@pytest.mark.parametrize(
    ("to", "bearing"), [((0.0, 5.0), 0.0), ((5.0, 0.0), 90.0), ((0.0, -5.0), 180.0),
                        ((-5.0, 0.0), 270.0), ((-1.0, 1.0), 315.0)],
)  # fmt: skip
def test_bearing_is_clockwise_from_north(to: tuple[float, float], bearing: float) -> None:
    """GIVEN a target north, east, south, west or north-west WHEN taking the bearing THEN it is
    0, 90, 180, 270 or 315 deg; the distance is the straight line."""
    assert bearing_deg(0.0, 0.0, *to) == pytest.approx(bearing, abs=1e-12)
    assert distance_m(0.0, 0.0, *to) == pytest.approx(math.hypot(*to))


@pytest.mark.parametrize("bearing", [0.0, 45.0, 90.0, 200.0, 315.0, 359.9])
def test_bearing_vector_points_along_the_bearing(bearing: float) -> None:
    """GIVEN a bearing WHEN turned into a unit vector THEN it has length 1 and points back
    along the same bearing."""
    dx, dy = bearing_vector(bearing)
    assert math.hypot(dx, dy) == pytest.approx(1.0, abs=1e-15)
    assert bearing_deg(0.0, 0.0, dx, dy) == pytest.approx(bearing, abs=1e-9)
