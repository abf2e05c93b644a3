"""controller_b1.coverage.validate: either orientation, a repeated closing point and integers
are accepted; bad input raises ValueError naming the argument."""

from __future__ import annotations

import pytest
from coverage_cases import U_AREA, RECT_100x40

from controller_b1.coverage import lane_spacing_m, plan_coverage


def test_orientation_and_a_repeated_closing_point_do_not_matter() -> None:
    """GIVEN the area clockwise, counter-clockwise, and closed with its first point again WHEN
    planning THEN the same plan."""
    reference = plan_coverage(U_AREA, 5.0, (0.0, 0.0))
    assert plan_coverage(U_AREA[::-1], 5.0, (0.0, 0.0)) == reference
    assert plan_coverage([*U_AREA, U_AREA[0]], 5.0, (0.0, 0.0)) == reference


def test_integer_input_is_accepted() -> None:
    """GIVEN integer coordinates and swath WHEN planning THEN floats out, as with float input."""
    plan = plan_coverage([(0, 0), (100, 0), (100, 40), (0, 40)], 5, (0, 0))
    assert plan == plan_coverage(RECT_100x40, 5.0, (0.0, 0.0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"area_points": [(0, 0), (1, 0)]}, "area_points: needs at least 3 distinct points, got 2"),
        ({"area_points": [(0, 0), (1, 0), (1, 0), (0, 0)]},
         "area_points: needs at least 3 distinct points, got 2"),
        ({"area_points": [(0, 0), (1, 1), (2, 2)]}, "area_points: the polygon has zero area"),
        ({"area_points": [(0, 0), (10, 10), (10, 0), (0, 8)]},
         "area_points: self-intersecting (edge 0 meets edge 2)"),
        ({"area_points": [(0, 0), (10, 0), (10, 10), (5, 0), (0, 10)]},
         "area_points: self-intersecting (edge 0 meets edge 2)"),
        ({"area_points": [(0, 0), (10, 0), (10, 10), (10, 5), (0, 10)]},
         "area_points: self-intersecting (edge 1 meets edge 2)"),
        ({"area_points": [(0, 0), (10, float("nan")), (0, 10)]},
         "area_points: must be a pair of finite numbers, got (10, nan)"),
        ({"area_points": [(0, 0, 1), (10, 0), (0, 10)]},
         "area_points: must be a pair of finite numbers, got (0, 0, 1)"),
        ({"swath_m": 0.0}, "swath_m: must be a finite number > 0, got 0.0"),
        ({"swath_m": -5.0}, "swath_m: must be a finite number > 0, got -5.0"),
        ({"swath_m": float("inf")}, "swath_m: must be a finite number > 0, got inf"),
        ({"overlap": 1.0}, "overlap: must be in [0, 1), got 1.0"),
        ({"overlap": -0.01}, "overlap: must be in [0, 1), got -0.01"),
        ({"overlap": float("nan")}, "overlap: must be in [0, 1), got nan"),
        ({"lane_heading_deg": float("nan")}, "lane_heading_deg: must be a finite number, got nan"),
        ({"start": (0.0,)}, "start: must be a pair of finite numbers, got (0.0,)"),
        ({"start_corner": "north"},
         "start_corner: must be one of sw, se, nw, ne or a point, got 'north'"),
        ({"start_corner": (1.0, "x")},
         "start_corner: must be a pair of finite numbers, got (1.0, 'x')"),
    ],
)  # fmt: skip
def test_bad_input_raises_value_error_naming_the_argument(
    kwargs: dict[str, object], message: str
) -> None:
    """GIVEN one bad argument WHEN planning THEN ValueError with a message naming it."""
    arguments: dict[str, object] = {"area_points": RECT_100x40, "swath_m": 5.0, "start": (0, 0)}
    arguments.update(kwargs)
    with pytest.raises(ValueError) as raised:
        plan_coverage(**arguments)  # type: ignore[arg-type]
    assert str(raised.value) == message


def test_lane_spacing_rejects_bad_swath_and_overlap() -> None:
    """GIVEN a bad swath or overlap WHEN computing w_t THEN ValueError naming the argument."""
    with pytest.raises(ValueError, match=r"^swath_m: must be a finite number > 0, got -1$"):
        lane_spacing_m(-1, 0.2)
    with pytest.raises(ValueError, match=r"^overlap: must be in \[0, 1\), got 1$"):
        lane_spacing_m(5.0, 1)
