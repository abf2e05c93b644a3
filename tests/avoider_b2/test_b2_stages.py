"""avoider_b2.vfh: each VFH+ stage on its own, on arrays, with hand-computed outcomes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avoider_b2.vfh import (
    binary_histogram,
    candidate_directions,
    gather_active,
    masked_histogram,
    primary_histogram,
    select_direction,
    turning_limits,
    wrap180,
    wrap360,
)

WINDOW = 61
CENTRE = 30.5  # the vehicle at the centre of window cell (30, 30)
A, B = 10.0, 0.01  # the defaults: a = 10, b = (a - 1) / 30^2
R_RS = 12.0  # r_rs = 1 m + 5 m = 6 m = 12 cells of 0.5 m


def _primary(
    cells: dict[tuple[int, int], int], sectors: int = 360, r_rs: float = R_RS
) -> np.ndarray:
    window = np.zeros((WINDOW, WINDOW), np.uint8)
    for (u, v), c in cells.items():
        window[u, v] = c
    size = WINDOW * WINDOW
    dx, dy, cv = np.zeros(size), np.zeros(size), np.zeros(size)
    count = gather_active(window, 0, 0, WINDOW, CENTRE, CENTRE, 30.0, dx, dy, cv)
    out = np.zeros(sectors)
    primary_histogram(dx, dy, cv, count, A, B, r_rs, np.zeros(sectors + 1, np.int64), out)
    return out


def _sectors(*runs: tuple[int, int], n: int = 360) -> set[int]:
    out: set[int] = set()
    for first, last in runs:
        out |= {k % n for k in range(first, last + 1)}
    return out


def test_stage1_a_far_cell_adds_its_magnitude_over_its_enlarged_interval_across_north() -> None:
    """GIVEN one cell with c = 15 twenty cells (10 m) due north of the vehicle, r_rs = 12 cells
    WHEN stage 1 runs with 360 sectors
    THEN exactly the sectors within gamma = asin(12/20) = 36.87 deg of north (324..359 and 0..36,
    across 0/360) hold m = 15^2 (10 - 0.01 * 20^2) = 1350, and all others 0."""
    h = _primary({(30, 50): 15})
    assert set(np.flatnonzero(h).tolist()) == _sectors((-36, 36))
    assert set(h[h > 0].tolist()) == {1350.0}


def test_stage1_a_cell_inside_the_enlargement_radius_blocks_a_half_plane() -> None:
    """GIVEN one cell 8 cells (4 m) north, inside r_rs = 12 cells (6 m)
    WHEN stage 1 runs
    THEN gamma is 90 deg: the 181 sectors from 270 through 0 to 90 hold m = 225 (10 - 0.64)."""
    h = _primary({(30, 38): 15})
    assert set(np.flatnonzero(h).tolist()) == _sectors((-90, 90))
    assert set(h[h > 0].tolist()) == {225 * 9.36}


def test_stage1_only_the_disc_of_the_window_is_active_and_magnitudes_add() -> None:
    """GIVEN a cell in the window's corner (42 cells away), one on the disc's edge (30 cells
    due south, where m = c^2 exactly) and one 10 m north
    WHEN stage 1 runs
    THEN the corner cell contributes nothing and the edge cell adds c^2 = 9 over its interval
    (157..203, gamma = asin(12/30) = 23.6 deg) next to the north cell's."""
    h = _primary({(0, 0): 15, (30, 0): 3, (30, 50): 15})
    gamma_edge = math.degrees(math.asin(12 / 30))
    south = _sectors((180 - math.floor(gamma_edge), 180 + math.floor(gamma_edge)))
    assert set(np.flatnonzero(h == 9.0).tolist()) == south
    assert set(np.flatnonzero(h).tolist()) == south | _sectors((-36, 36))


@pytest.mark.parametrize("sectors", [d for d in range(1, 361) if 360 % d == 0])
def test_stage1_works_for_every_divisor_of_360(sectors: int) -> None:
    """GIVEN one cell 10 m north (gamma = 36.87 deg) and alpha = 360 / n for each divisor n
    WHEN stage 1 runs
    THEN exactly the sectors k with k * alpha in [-36.87, 36.87] (mod 360) hold 1350."""
    alpha = 360 / sectors
    gamma = math.degrees(math.asin(12 / 20))
    expected = {k % sectors for k in range(-sectors, sectors) if abs(k * alpha) <= gamma}
    h = _primary({(30, 50): 15}, sectors=sectors)
    assert set(np.flatnonzero(h).tolist()) == expected
    assert set(h[h > 0].tolist()) <= {1350.0}


def test_stage2_hysteresis_keeps_the_previous_state_between_the_thresholds() -> None:
    """GIVEN tau_low = 100, tau_high = 200 and densities below, at, between, at and above them
    WHEN stage 2 runs once from all blocked and once from all free
    THEN below 100 is free and above 200 blocked either way; 100, 150 and 200 (the thresholds
    themselves included) keep whatever they were."""
    primary = np.array([99.999, 100.0, 150.0, 200.0, 200.001])
    out = np.zeros(5, np.uint8)
    binary_histogram(primary, np.ones(5, np.uint8), 100.0, 200.0, out)
    assert out.tolist() == [0, 1, 1, 1, 1]
    binary_histogram(primary, np.zeros(5, np.uint8), 100.0, 200.0, out)
    assert out.tolist() == [0, 0, 0, 0, 1]


def _limits(
    cells: list[tuple[float, float, float]], heading: float, radius: float
) -> tuple[float, float]:
    dx = np.array([c[0] for c in cells])
    dy = np.array([c[1] for c in cells])
    cv = np.array([c[2] for c in cells])
    return turning_limits(dx, dy, cv, len(cells), heading, radius, radius, 3.0, 6.0)


def test_stage3_a_turning_radius_of_zero_masks_nothing() -> None:
    """GIVEN confirmed cells hard on both sides and H^B with sector 100 blocked
    WHEN the turning radius is 0 (hovering: the AUH turns on the spot)
    THEN both limits stay at 180 deg and H^M equals H^B."""
    right, left = _limits([(2.0, 0.5, 15), (-2.0, 0.5, 15), (0.5, -2.0, 15)], 0.0, 0.0)
    assert (right, left) == (180.0, 180.0)
    binary = np.zeros(360, np.uint8)
    binary[100] = 1
    masked = np.zeros(360, np.uint8)
    masked_histogram(binary, 0.0, right, left, masked)
    assert np.array_equal(masked, binary)


@pytest.mark.parametrize(
    ("heading", "cell", "expected"),
    [
        (0.0, (4.0, 0.0), (90.0, 180.0)),  # due east, right of north
        (0.0, (-4.0, 0.0), (180.0, 90.0)),  # due west, left of north
        (90.0, (0.0, -4.0), (90.0, 180.0)),  # due south, right of east
        (0.0, (4.0, 4.0), (45.0, 180.0)),  # north-east, right
        (0.0, (20.0, 0.0), (180.0, 180.0)),  # east but beyond r + r_rs of the right centre
    ],
)
def test_stage3_a_close_cell_limits_the_turn_on_its_side(
    heading: float, cell: tuple[float, float], expected: tuple[float, float]
) -> None:
    """GIVEN a turning radius of 2 cells, r_rs = 3 cells and one confirmed cell
    WHEN the limits are computed
    THEN a cell within r + r_rs of the turning centre on its side limits that side's turn to
    the cell's direction (1998 VFH+ eq. 9); a cell beyond that closes nothing."""
    assert _limits([(cell[0], cell[1], 15.0)], heading, 2.0) == expected


def test_stage3_masks_everything_past_the_limit_back_to_the_rear() -> None:
    """GIVEN heading 0, a right limit of 90 deg and a left limit of 180 deg, all of H^B free
    WHEN stage 3 builds H^M
    THEN sectors 91..179 (right of the limit, down to the rear) are masked and 180 (the rear
    itself, reached turning left) and every other sector stay free."""
    masked = np.zeros(360, np.uint8)
    masked_histogram(np.zeros(360, np.uint8), 0.0, 90.0, 180.0, masked)
    assert set(np.flatnonzero(masked).tolist()) == _sectors((91, 179))


def test_stage3_ignores_cells_below_the_mask_certainty() -> None:
    """GIVEN a cell hard to the right with c = 5 < mask_certainty 6
    WHEN the limits are computed with a turning radius of 2 cells
    THEN nothing is limited."""
    assert _limits([(4.0, 0.0, 5.0)], 0.0, 2.0) == (180.0, 180.0)


def _candidates(blocked: set[int], target: float, s_max: int = 16) -> list[float]:
    masked = np.zeros(360, np.uint8)
    masked[list(blocked)] = 1
    out = np.zeros(542)
    flags = np.zeros(542, np.uint8)
    count = candidate_directions(masked, target, s_max, out, flags)
    return out[:count].tolist()


def test_stage4_an_opening_across_north_is_one_opening() -> None:
    """GIVEN sectors 100..259 blocked, so 260..359 and 0..99 are free (200 sectors)
    WHEN stage 4 lists the candidates for target 0
    THEN there is one wide opening: its borders moved 8 sectors in (268 and 91) and the target
    (0), which lies between them."""
    assert _candidates(_sectors((100, 259)), 0.0) == [268.0, 91.0, 0.0]


def test_stage4_a_narrow_opening_gives_its_centre() -> None:
    """GIVEN free sectors 10..19 only (10 < s_max = 16)
    WHEN stage 4 runs for a target at 14
    THEN the centre 14.5 is the only candidate, not the target."""
    assert _candidates(set(range(360)) - set(range(10, 20)), 14.0) == [14.5]


def test_stage4_a_wide_opening_gives_its_borders_moved_s_max_over_2_inwards() -> None:
    """GIVEN free sectors 100..199 (100 sectors, wide)
    WHEN stage 4 runs for targets 150 (between the moved borders) and 105 (within 8 of a border)
    THEN the candidates are 108 and 191, plus 150 in the first case only."""
    blocked = set(range(360)) - set(range(100, 200))
    assert _candidates(blocked, 150.0) == [108.0, 191.0, 150.0]
    assert _candidates(blocked, 105.0) == [108.0, 191.0]


def test_stage4_an_opening_of_exactly_s_max_sectors_is_wide() -> None:
    """GIVEN free sectors 10..25 (exactly 16 = s_max) WHEN stage 4 runs
    THEN it is wide: 10 + 8 = 18 and 25 - 8 = 17."""
    assert _candidates(set(range(360)) - set(range(10, 26)), 200.0) == [18.0, 17.0]


def test_stage4_all_free_gives_the_target_and_all_blocked_gives_nothing() -> None:
    """GIVEN no blocked sector, then every sector blocked
    WHEN stage 4 runs
    THEN the first gives the target alone, the second no candidate and select says -1."""
    assert _candidates(set(), 37.25) == [37.25]
    assert _candidates(set(range(360)), 37.25) == []
    assert select_direction(np.zeros(4), 0, 0.0, 0.0, math.nan, 5.0, 2.0, 2.0) == -1


def test_stage4_cost_weights_and_the_previous_direction_decide() -> None:
    """GIVEN candidates 40 and 320, symmetric about the target 0 and the heading 0
    WHEN the previous direction is 300, then 60, then none
    THEN the previous direction breaks the symmetry (320, then 40); with none, the exact tie
    goes to the smaller angle (40)."""
    c = np.array([40.0, 320.0])
    assert select_direction(c, 2, 0.0, 0.0, 300.0, 5.0, 2.0, 2.0) == 1
    assert select_direction(c, 2, 0.0, 0.0, 60.0, 5.0, 2.0, 2.0) == 0
    assert select_direction(c[::-1].copy(), 2, 0.0, 0.0, math.nan, 5.0, 2.0, 2.0) == 1


def test_stage4_cost_is_the_weighted_sum_of_wrapped_differences() -> None:
    """GIVEN candidates 30 and 300, target 0, heading 0, previous 300
    WHEN the cost 5 D(c, 0) + 2 D(c, 0) + 2 D(c, 300) is applied
    THEN 30 costs 150 + 60 + 180 = 390 and 300 costs 300 + 120 + 0 = 420: 30 wins; with
    mu1 = 1 instead, 30 costs 270 and 300 costs 180: 300 wins."""
    c = np.array([30.0, 300.0])
    assert select_direction(c, 2, 0.0, 0.0, 300.0, 5.0, 2.0, 2.0) == 0
    assert select_direction(c, 2, 0.0, 0.0, 300.0, 1.0, 2.0, 2.0) == 1


@pytest.mark.parametrize(
    ("angle", "w360", "w180"),
    [
        (0.0, 0.0, 0.0),
        (-0.0, 0.0, 0.0),
        (360.0, 0.0, 0.0),
        (-1e-18, 0.0, -1e-18),
        (180.0, 180.0, 180.0),
        (-180.0, 180.0, 180.0),
        (540.5, 180.5, -179.5),
        (-90.0, 270.0, -90.0),
    ],
)
def test_angle_wrapping_stays_in_range(angle: float, w360: float, w180: float) -> None:
    """GIVEN angles on and around the wrap points WHEN wrapped
    THEN wrap360 is in [0, 360) (a tiny negative never becomes 360) and wrap180 in (-180, 180]."""
    assert wrap360(angle) == w360 and math.copysign(1.0, wrap360(angle)) == 1.0
    assert wrap180(angle) == w180
