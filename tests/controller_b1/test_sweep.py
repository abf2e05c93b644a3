"""controller_b1.sweep: fans of bearings and what an echo means (paper section 2.3)."""

from __future__ import annotations

import pytest

from controller_b1.sweep import (
    LOOK_CORRIDOR_NEAR_M,
    SweepConfig,
    classify,
    corridor_far_m,
    fan,
    full_circle,
    sweep_bearings,
)


def test_table1_detection_number_gives_the_narrow_fan_of_29_directions() -> None:
    """GIVEN Table 1 (step 1 deg, detection number 15) WHEN sweeping around north
    THEN 29 bearings from 346 to 14 deg, left to right, wrapped across 0/360."""
    config = SweepConfig()
    bearings = fan(0.0, config.half_width_deg, config.angle_step_deg)
    assert len(bearings) == 29
    assert bearings[0] == pytest.approx(346.0) and bearings[-1] == pytest.approx(14.0)
    assert bearings[14] == 0.0
    assert all(0.0 <= b < 360.0 for b in bearings)


def test_the_target_outside_the_fan_gets_its_own_fan() -> None:
    config = SweepConfig(danger_half_width_deg=0.0)
    inside = sweep_bearings(0.0, 10.0, config)
    assert len(inside) == 29
    both = sweep_bearings(0.0, 90.0, config)
    assert len(both) == 58
    assert both[29] == pytest.approx(76.0) and both[-1] == pytest.approx(104.0)


def test_the_danger_sweep_looks_45_degrees_either_side_of_the_heading_by_default() -> None:
    bearings = sweep_bearings(0.0, 10.0, SweepConfig())
    assert len(bearings) == 91
    assert bearings[0] == pytest.approx(315.0) and bearings[-1] == pytest.approx(45.0)
    inside = sweep_bearings(0.0, 40.0, SweepConfig())
    assert len(inside) == 91  # the target lies inside the wide fan: no second fan
    behind = sweep_bearings(0.0, 180.0, SweepConfig())
    assert len(behind) == 91 + 29 and behind[91] == pytest.approx(166.0)


def test_a_danger_echo_outside_the_sweep_gets_the_paper_fan_first() -> None:
    """GIVEN the default +-45 deg danger sweep round north WHEN the echo that called it lies 80
    deg to the left THEN the sweep starts with the +-14 deg fan round the echo (where the vehicle
    points), then the +-45 deg fan; an echo inside the sweep, or inside the target's own fan,
    changes nothing."""
    config = SweepConfig()
    bearings = sweep_bearings(0.0, 10.0, config, echo_deg=280.0)
    assert len(bearings) == 29 + 91
    assert bearings[0] == pytest.approx(266.0) and bearings[28] == pytest.approx(294.0)
    assert bearings[29:] == sweep_bearings(0.0, 10.0, config)
    assert sweep_bearings(0.0, 10.0, config, echo_deg=320.0) == sweep_bearings(0.0, 10.0, config)
    behind = sweep_bearings(0.0, 180.0, config)
    assert sweep_bearings(0.0, 180.0, config, echo_deg=170.0) == behind


def test_blocked_sweep_covers_the_whole_circle_once() -> None:
    bearings = full_circle(90.0, SweepConfig(blocked_step_deg=5.0))
    assert len(bearings) == 72
    assert len(set(round(b, 6) for b in bearings)) == 72
    assert bearings[0] == pytest.approx(270.0)


@pytest.mark.parametrize(
    ("range_m", "kind"),
    [
        (None, "clear"),
        (15.0, "clear"),
        (14.999, "detected"),
        (5.0, "detected"),
        (4.999, "danger"),
        (0.0, "danger"),
    ],
)
def test_classify_at_the_boundaries(range_m: float | None, kind: str) -> None:
    assert classify(range_m, SweepConfig()) == kind


def test_fan_refuses_a_zero_step() -> None:
    with pytest.raises(ValueError, match=r"step_deg: must be > 0, got 0\.0"):
        fan(0.0, 10.0, 0.0)


def test_fans_under_a_wide_beam_are_pinged_at_half_its_width() -> None:
    """GIVEN the default half-beam fraction WHEN a fan's step is asked for an exact ray, a 10 deg
    cone and a 6 deg cone THEN 1 deg (Table 1), 5 deg, and a 5 deg step stays 5 deg; the danger
    sweep under the 10 deg cone is 19 bearings 5 deg apart over the same +-45 deg."""
    config = SweepConfig()
    assert config.fan_step_deg(1.0, 0.0) == 1.0
    assert config.fan_step_deg(1.0, 10.0) == pytest.approx(5.0)
    assert config.fan_step_deg(5.0, 6.0) == 5.0
    assert SweepConfig(beam_step_fraction=0.0).fan_step_deg(1.0, 25.0) == 1.0
    bearings = sweep_bearings(0.0, 10.0, config, config.fan_step_deg(config.angle_step_deg, 10.0))
    assert len(bearings) == 19
    assert bearings[0] == pytest.approx(315.0) and bearings[-1] == pytest.approx(45.0)


def test_the_look_corridor_reaches_to_the_waypoint_and_past_a_short_leg() -> None:
    """A long leg is checked to 6 m, a 4.5 m one to its waypoint; a leg shorter than the
    corridor's 3 m near end is checked to 6 m along its course (a revisit chain's 1-3 m steps
    were never checked at all), and a corridor of 0 stays off."""
    assert corridor_far_m(20.0, 6.0) == 6.0
    assert corridor_far_m(4.5, 6.0) == 4.5
    assert corridor_far_m(1.6, 6.0) == 6.0
    assert corridor_far_m(0.0, 6.0) == 6.0
    assert corridor_far_m(1.6, 0.0) < LOOK_CORRIDOR_NEAR_M
