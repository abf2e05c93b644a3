"""avoider_b2.steer with VfhParams.matlab(): hand-computed controllerVFH answers.

In MATLAB's frame (counter-clockwise, radians) the default 180 sectors are centred on the odd
degrees -179, -177, ..., 179; our angles are the same directions measured clockwise, so a
MATLAB angle a is our (-a) mod 360. INSET = degrees(0.4 rad), a wide opening's border inset.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from avoider_b2 import SteerState, VfhParams, steer

INSET = math.degrees(0.4)
LOW = VfhParams.matlab(histogram_thresholds=(0.5, 0.8))


def _blocked_matlab_deg(bits: np.ndarray, params: VfhParams = LOW) -> list[int]:
    """Blocked sectors as MATLAB centre angles in whole degrees."""
    n = params.sectors
    centres = -180.0 + (np.arange(n) + 0.5) * 360.0 / n
    return [round(c) for c in centres[np.flatnonzero(bits)]]


def test_one_return_ahead_blocks_its_enlarged_sectors_and_the_tie_goes_right() -> None:
    """GIVEN one return 1 m dead ahead, thresholds [0.5 0.8], other properties at MATLAB's
    defaults: weight 2 - 1 = 1, gamma = asin(0.2 / 1) = 11.54 deg
    WHEN steering towards the target straight ahead
    THEN the 12 sectors centred -11..11 deg hold 1 and are blocked; the openings give
    +-(13 deg + 0.4 rad), equally cheap, and the tie goes to MATLAB's smaller angle,
    -(13 deg + 0.4 rad): in our frame 13 + 22.918 = 35.918 deg, to the right."""
    result = steer([1.0], [0.0], 0.0, LOW)
    assert _blocked_matlab_deg(result.binary) == list(range(-11, 12, 2))
    assert set(result.primary.tolist()) == {0.0, 1.0}
    assert result.heading_deg == pytest.approx(13.0 + INSET, abs=1e-9)


def test_one_return_ahead_and_a_free_target_on_the_left() -> None:
    """GIVEN the same return and the target at our 300 deg (MATLAB +60 deg), its nearest
    sector free
    WHEN steering
    THEN the target itself wins: cost 2 * 60 + 2 * 60 = 240 deg against 5 * 24.1 + 4 * 35.9 for
    the nearest border. Heading 300."""
    assert steer([1.0], [0.0], 300.0, LOW).heading_deg == pytest.approx(300.0, abs=1e-9)


def test_two_returns_leave_a_narrow_opening_that_wins() -> None:
    """GIVEN returns 1 m ahead and 0.3 m at MATLAB +60 deg (our 300): the second blocks centres
    19..101 (gamma = asin(0.2 / 0.3) = 41.8 deg) and, 0.219 m from the left turning centre
    (closer than 0.1 + 0.2), masks every centre above 60
    WHEN steering towards the target ahead
    THEN only 13, 15, 17 stay free on the left: a narrow opening (4 deg < 0.8 rad) whose centre
    15 deg costs 9 * 15 = 135, less than 9 * 35.9 for the right-hand border: our 345 deg."""
    result = steer([1.0, 0.3], [0.0, 300.0], 0.0, LOW)
    blocked = set(_blocked_matlab_deg(result.masked))
    assert {13, 15, 17}.isdisjoint(blocked)
    assert set(range(-11, 12, 2)) | set(range(19, 180, 2)) <= blocked
    assert result.heading_deg == pytest.approx(345.0, abs=1e-9)


def test_a_close_return_on_the_right_masks_back_to_the_rear_even_with_the_target_there() -> None:
    """GIVEN a return 0.25 m to the right (MATLAB -90 deg), 0.15 m from the right turning centre
    (closer than 0.3), and the target behind on the right (our 150 deg, MATLAB -150)
    WHEN steering
    THEN every centre below -90 is masked, the target's sector with them; the best remaining
    candidate is the free run's first centre plus 0.4 rad: -35 deg + 22.9 deg, our 12.08 deg."""
    result = steer([0.25], [90.0], 150.0, LOW)
    masked = set(_blocked_matlab_deg(result.masked))
    assert set(range(-179, -90, 2)) <= masked
    assert -151 in masked and -35 not in masked
    assert result.heading_deg == pytest.approx(35.0 - INSET, abs=1e-9)


def test_hysteresis_keeps_sectors_between_the_thresholds_blocked() -> None:
    """GIVEN a first step with a return 1 m ahead (H = 1 > 0.8 blocks centres -11..11)
    WHEN the next step sees it at 1.3 m (H = 0.7, between the thresholds, over centres -7..7)
    THEN -7..7 stay blocked, 9 and 11 (now H = 0) are free again, and with the previous
    direction -35.9 deg the right border -(9 deg + 0.4 rad) wins: our 9 + 22.9 deg."""
    state = SteerState()
    first = steer([1.0], [0.0], 0.0, LOW, state)
    assert first.heading_deg == pytest.approx(13.0 + INSET, abs=1e-9)
    second = steer([1.3], [0.0], 0.0, LOW, state)
    assert second.primary.max() == pytest.approx(0.7)
    assert _blocked_matlab_deg(second.binary) == list(range(-7, 8, 2))
    assert second.heading_deg == pytest.approx(9.0 + INSET, abs=1e-9)


def test_returns_outside_the_distance_limits_count_for_nothing() -> None:
    """GIVEN returns at 0.01 m and 2.5 m, outside DistanceLimits [0.05 2]
    WHEN steering ahead THEN nothing is blocked and the heading is the target, 0."""
    result = steer([0.01, 2.5], [0.0, 10.0], 0.0, LOW)
    assert not result.masked.any() and result.heading_deg == 0.0


def test_with_default_thresholds_close_returns_all_round_leave_no_direction() -> None:
    """GIVEN MATLAB's default thresholds [3 10] and six returns 0.1 m dead ahead
    (weight 6 * 1.9 = 11.4 > 10, gamma just under 90 deg, inside both turning circles)
    WHEN steering THEN nothing is reachable: no heading, and the previous direction is none."""
    state = SteerState(previous_deg=10.0)
    result = steer([0.1] * 6, [0.0] * 6, 0.0, VfhParams.matlab(), state)
    assert result.heading_deg is None and result.masked.all()
    assert state.previous_deg is None


def test_matlab_profile_defaults_are_controllervfh_defaults() -> None:
    """GIVEN VfhParams.matlab() WHEN read THEN it holds controllerVFH's documented defaults."""
    p = VfhParams.matlab()
    assert (p.profile, p.sectors, p.distance_limits_m) == ("matlab", 180, (0.05, 2.0))
    assert (p.robot_radius_m, p.safety_distance_m, p.turning_radius_m) == (0.1, 0.1, 0.1)
    assert (p.tau_low, p.tau_high, p.mu1, p.mu2, p.mu3) == (3.0, 10.0, 5.0, 2.0, 2.0)


def test_steer_in_the_paper_profile_runs_our_stages_on_the_scan() -> None:
    """GIVEN the paper profile (Table 1 vehicle, r_rs = 6 m) and a scan of a wall 10 m ahead
    spanning -20..20 deg
    WHEN steering towards 0 THEN straight ahead is blocked and the heading leaves the wall's
    enlarged span, with histograms over 360 sectors at 0, 1, ..., 359 deg."""
    angles = list(range(-20, 21))
    ranges = [10.0 / math.cos(math.radians(a)) for a in angles]
    result = steer(ranges, angles, 0.0, VfhParams())
    assert result.binary[0] == 1 and result.sector_deg.tolist() == list(range(360))
    assert result.heading_deg is not None and 40.0 < result.heading_deg < 320.0
