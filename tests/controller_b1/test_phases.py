"""controller_b1.phases: revisit rounds planned from B1's coverage map, planned again when they
give a waypoint up, and when they stop."""

from __future__ import annotations

import math

import pytest

from controller_b1.config import B1Config
from controller_b1.drivers import MissionSpec, Ping
from controller_b1.echoes import EchoMap
from controller_b1.mission import Mission, MissionConfig
from controller_b1.phases import ESCAPE_REPLANS, EscapeStep, Phases, Revisits
from controller_b1.revisit import RevisitConfig

AREA = ((0.0, 0.0), (40.0, 0.0), (40.0, 40.0), (0.0, 40.0))
SPEC = MissionSpec("square", AREA, 4.0, 0.0, 0.0, None, 5.0, 0.2, lane_heading_deg=0.0)


def _fly(revisits: Revisits, xs: list[float]) -> None:
    for x in xs:
        for k in range(0, 81):
            revisits.track(x, k * 0.5)
        revisits.map.break_track()


def _done_mission() -> Mission:
    mission = Mission(((4.0, 40.0),), (4.0, 0.0), 0.8, MissionConfig(), clearance_m=3.0)
    mission.attempt_current(0.0, 4.0, 40.0)
    return mission


def test_the_half_left_unswept_is_revisited_and_nothing_once_all_is_swept() -> None:
    revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0)
    assert revisits is not None
    _fly(revisits, [4.0, 12.0])  # the western lanes only: x 0-16 swept, 16-40 not
    phase = revisits.next_phase(_done_mission(), 12.0, 40.0, 100.0)
    assert phase is not None and phase.waypoints
    assert all(x > 14.0 for x, _ in phase.waypoints)  # it goes where the swath has not been
    _fly(revisits, [20.0, 28.0, 36.0])
    assert revisits.next_phase(phase, 36.0, 40.0, 200.0) is None
    summary = revisits.summary([phase])
    assert summary["rounds"] == 2 and summary["map_covered_fraction"] > 0.99
    assert summary["started_s"] == [100.0]  # the second round had nothing to fly


def test_echoes_make_a_region_behind_a_narrow_gap_unreachable() -> None:
    """GIVEN a wall across the area at y = 20 with a 4 m gap (narrower than 2 r_rs = 6 m) and
    the south half swept WHEN planning THEN the north half is reported, not flown into."""
    revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0)
    assert revisits is not None
    for k in range(81):
        x = k * 0.5
        if not 18.0 <= x <= 22.0:
            for _ in range(3):
                revisits.ping(x, 15.0, Ping(0.0, 0.0, 5.0), 15.0)
                revisits.echo(x, 20.0)  # where the loop's placer puts an exact ray's echo
    for x in (4.0, 12.0, 20.0, 28.0, 36.0):
        for k in range(0, 36):
            revisits.track(x, k * 0.5)
        revisits.map.break_track()
    revisits.next_phase(_done_mission(), 20.0, 10.0, 100.0)
    reasons = {item["reason"] for item in revisits.summary([])["unreachable"]}
    assert "narrow" in reasons


def test_a_point_to_point_leg_has_no_revisits() -> None:
    leg = MissionSpec("leg", (), 0.0, 0.0, 0.0, (0.0, 50.0), 5.0, 0.2)
    assert Revisits.for_mission(leg, B1Config(), radius_m=1.0) is None


def test_a_cones_ping_marks_its_axis_and_the_axes_halfway_to_its_edges_crossed() -> None:
    """GIVEN an echo 8 m north of the area's middle WHEN it comes from a 10 deg cone THEN the
    cells on the bearings 357.5 and 2.5 deg, 7 m out (0.31 m either side of the axis), are
    crossed too; from an exact ray only the axis is."""
    crossed = {}
    for beam in (0.0, 10.0):
        revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0, beam_width_deg=beam)
        assert revisits is not None
        revisits.ping(20.25, 10.0, Ping(0.0, 0.0, 8.0), 15.0)
        cmap = revisits.map
        crossed[beam] = [bool(cmap.free[cmap.cell_of(20.25 + dx, 17.0)]) for dx in (-0.3, 0.0, 0.3)]
    assert crossed == {0.0: [False, True, False], 10.0: [True, True, True]}


def test_a_cones_return_beyond_an_echo_clears_it_from_the_map_and_an_exact_ray_does_not() -> None:
    """GIVEN an echo confirmed 6 m north of the vehicle and revisit.cone_clearing on WHEN a
    ping due north returns at 10 m THEN under a 10 deg cone (the nearest return anywhere in it:
    nothing was at 6 m) the echo is forgotten; under an exact ray it stays (a ray grazing a
    face passes the face's own echoes); a cone that returned at 6.3 m, within the 0.5 m margin,
    keeps it; with cone_clearing off (the default) it stays."""
    on = B1Config(revisit=RevisitConfig(cone_clearing=True))
    kept = {}
    for config, beam, range_m in (
        (on, 10.0, 10.0),
        (on, 0.0, 10.0),
        (on, 10.0, 6.3),
        (B1Config(), 10.0, 10.0),
    ):
        revisits = Revisits.for_mission(SPEC, config, radius_m=1.0, beam_width_deg=beam)
        assert revisits is not None
        revisits.echo(20.25, 16.0)
        revisits.echo(20.25, 16.0)
        revisits.ping(20.25, 10.0, Ping(0.0, 0.0, range_m), 15.0)
        kept[config is on, beam, range_m] = revisits.map.echo_hits.get(
            revisits.map.cell_of(20.25, 16.0), 0
        )
    assert kept == {
        (True, 10.0, 10.0): 0,
        (True, 0.0, 10.0): 2,
        (True, 10.0, 6.3): 2,
        (False, 10.0, 10.0): 2,
    }


def test_routes_keep_r_rs_at_cell_centres_for_a_ray_and_at_whole_cells_under_a_cone() -> None:
    """Under a cone B2's grid holds faces a few tenths of a metre into the water, so B1 plans
    its routes on whole cells there (Geometry.centre_routes)."""
    centres = {}
    for beam in (0.0, 10.0):
        revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0, beam_width_deg=beam)
        assert revisits is not None
        centres[beam] = revisits.geometry.centre_routes
    assert centres == {0.0: True, 10.0: False}


def _escaping(revisits: Revisits) -> tuple[Phases, Mission]:
    """The lane north from (20, 5) to (20, 35), stuck at (20, 10): two blocked answers in a row
    start an escape (over open water, so it leads straight on along the leg)."""
    main = Mission(((20.0, 35.0),), (20.0, 5.0), 0.8, MissionConfig(), clearance_m=3.0)
    phases = Phases(main, revisits)
    phases.note_answer(True, 20.0, 10.0, 100.0)
    phases.note_answer(True, 20.0, 10.0, 100.5)
    assert phases.escaping and phases.active is not main
    return phases, main


def _wall(revisits: Revisits, echoes: EchoMap, xs: range, y: float) -> None:
    """A confirmed wall along y, in the coverage map and in the missions' echo memory."""
    for k in xs:
        x = k * 0.25
        for _ in range(2):
            revisits.echo(x, y)
            echoes.add(x, y)


def test_an_escape_whose_way_crosses_a_wall_is_planned_again_round_it() -> None:
    """GIVEN an escape under way along the leg WHEN a wall across it (x 10-28 at y = 12) is
    confirmed THEN the next answer plans it again: the new way's first leg passes the wall's
    end, and the escape goes on (the leg it left is still suspended)."""
    revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0)
    assert revisits is not None
    phases, main = _escaping(revisits)
    first = phases.active
    _wall(revisits, first.echoes, range(40, 113), 12.0)
    phases.note_answer(False, 20.0, 10.0, 101.0)
    assert phases.escaping and phases.active is not first and phases.active is not main
    current = phases.active.current
    assert current is not None and (current[0] > 28.0 + 1.0 or current[1] < 12.0)
    phases.note_answer(False, 20.0, 10.0, 101.5)
    assert phases.active.current == current  # the new way crosses nothing: not planned again
    summary = revisits.summary([])
    assert (summary["escapes"], summary["escape_replans"]) == (1, 1)


def test_an_escape_with_no_way_round_the_wall_is_given_up_and_the_leg_resumes() -> None:
    """GIVEN an escape under way WHEN a wall across the whole area at y = 12 is confirmed THEN
    the next answer gives it up (no way is left to plan): the suspended leg is flown again. The
    wall runs on 1 m beyond the fence (2 m out), so no gap is left at either end."""
    revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0)
    assert revisits is not None
    phases, main = _escaping(revisits)
    _wall(revisits, phases.active.echoes, range(-12, 173), 12.0)
    phases.note_answer(False, 20.0, 10.0, 101.0)
    assert not phases.escaping and phases.active is main


def test_an_escape_planned_again_into_the_same_wall_is_given_up_after_its_replans() -> None:
    """GIVEN a wall across the escape's way that only the echo memory holds (the coverage map
    does not, so each plan leads straight through it again) WHEN answers keep coming THEN the
    escape is planned again ESCAPE_REPLANS times, and on the next answer given up."""
    revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0)
    assert revisits is not None
    phases, main = _escaping(revisits)
    echoes = phases.active.echoes
    for k in range(40, 113):
        echoes.add(k * 0.25, 12.0)
        echoes.add(k * 0.25, 12.0)
    planned = [phases.active]
    for k in range(ESCAPE_REPLANS):
        phases.note_answer(False, 20.0, 10.0, 101.0 + k)
        assert phases.escaping and phases.active not in planned
        planned.append(phases.active)
    phases.note_answer(False, 20.0, 10.0, 110.0)
    assert not phases.escaping and phases.active is main


def test_an_escape_steps_on_its_own_only_clear_of_every_point_of_an_echo_cell() -> None:
    """GIVEN an escape under way north along x = 20 from (20, 10) WHEN B2 says "blocked" and a
    confirmed echo cell's centre lies 1.7 m beside the point of a 0.5 m step (r_r + 0.5 m = 1.5
    m from its centre, but within that of a corner of the 0.5 m cell) THEN B1 does not step
    north; with the cell's centre 2.26 m away it steps north, and only an echo within 2.35 m
    ahead (the step's margin and one step more) is danger to the step."""
    revisits = Revisits.for_mission(SPEC, B1Config(), radius_m=1.0)
    assert revisits is not None
    phases, _ = _escaping(revisits)
    assert phases.escape_heading(20.0, 10.0, 0.5) == EscapeStep(
        0.0, pytest.approx(2.354, abs=1e-3), 0.5
    )
    echoes = phases.active.echoes
    for _ in range(2):
        echoes.add(21.75, 10.25)  # the cell (21.5-22, 10-10.5): centre 1.70 m from (20, 10.5)
    assert phases.escape_heading(20.0, 10.0, 0.5) is None
    phases, _ = _escaping(revisits)
    echoes = phases.active.echoes
    for _ in range(2):
        echoes.add(22.25, 10.75)  # the cell (22-22.5, 10.5-11): centre 2.26 m away
    step = phases.escape_heading(20.0, 10.0, 0.5)
    assert step is not None and step.heading_deg == 0.0


REPLANS_ON = B1Config(revisit=RevisitConfig(max_replans=16, stall_radius_m=1.0))
"""Replans and stalls on (both off by default)."""


def _round_one(config: B1Config, beam_width_deg: float = 0.0) -> tuple[Phases, Revisits]:
    """The western lanes flown (x 0-16 swept) and the lanes done: round 1 heads east."""
    revisits = Revisits.for_mission(SPEC, config, radius_m=1.0, beam_width_deg=beam_width_deg)
    assert revisits is not None
    _fly(revisits, [4.0, 12.0])
    phases = Phases(_done_mission(), revisits)
    assert phases.on_done(12.0, 40.0, 100.0)
    assert any(x > 30.0 for x, _ in phases.active.waypoints)
    return phases, revisits


def test_a_round_that_gives_a_waypoint_up_is_planned_again_on_what_it_found() -> None:
    """GIVEN round 1 planned over the unswept east (x 16-40) WHEN a wall is found at x = 28
    from beyond the fence to beyond the fence, and the round gives a waypoint up for it THEN
    the rest of the round is planned again from the pose: every new waypoint lies west of the
    wall by r_rs, the east of it is reported (only outside the fence), the new phase flies with
    the round's echo memory, and it is still round 1 (one replan counted). With the defaults
    (replans off) the round flies on as planned."""
    phases, revisits = _round_one(B1Config())
    _wall_x(revisits, phases.active.echoes, 28.0)
    assert not phases.on_given_up(20.0, 10.0, 150.0, [0])
    phases, revisits = _round_one(REPLANS_ON)
    first = phases.active
    _wall_x(revisits, first.echoes, 28.0)
    first.attempt_current(150.0, 20.0, 10.0)
    assert phases.on_given_up(20.0, 10.0, 150.0, [0])
    again = phases.active
    assert again is not first and again.echoes is first.echoes
    assert again.waypoints and all(x <= 28.0 - 3.0 for x, _ in again.waypoints)
    summary = revisits.summary(phases.rounds)
    assert (summary["rounds"], summary["round_replans"]) == (1, 1)
    assert {item["reason"] for item in summary["unreachable"]} == {"fence"}


def test_a_waypoint_the_echo_memory_already_rejected_when_planned_plans_nothing_again() -> None:
    """GIVEN round 1 planned while its echo memory already held an obstacle 1 m from one of its
    waypoints (the coverage map, which confirms by its own rule, does not) WHEN the round gives
    that waypoint up THEN it is not planned again (the map has learned nothing: the same plan
    would come back and give it up at once); WHEN it gives another one up THEN it is."""
    revisits = Revisits.for_mission(SPEC, REPLANS_ON, radius_m=1.0)
    assert revisits is not None
    _fly(revisits, [4.0, 12.0])
    done = _done_mission()
    planned = revisits.next_phase(done, 12.0, 40.0, 100.0)
    assert planned is not None and len(planned.waypoints) > 3
    bad = 2
    x, y = planned.waypoints[bad]
    done.echoes.add(x + 1.0, y)
    done.echoes.add(x + 1.0, y)  # the memory's second hit confirms it; the map has none
    phases = Phases(done, revisits)
    assert phases.on_done(12.0, 40.0, 100.0)
    assert phases.active.waypoints == planned.waypoints
    assert not phases.on_given_up(12.0, 40.0, 110.0, [bad])
    assert phases.on_given_up(12.0, 40.0, 120.0, [bad + 1])


def test_a_replan_that_would_leave_more_water_narrow_is_not_flown() -> None:
    """GIVEN round 1 planned over the unswept east WHEN a wall is found at x = 28 with a 4 m gap
    at y 18-22 (narrower than 2 r_rs: the map calls the east narrow, but VFH+ may still fly
    the old plan through) and the round gives a waypoint up THEN the new plan, which leaves
    the east narrow, is not flown: the old one flies on (with no gap at all, the test above,
    the east is reachable only outside the fence and the new plan is flown)."""
    phases, revisits = _round_one(REPLANS_ON)
    first = phases.active
    _wall_x(revisits, first.echoes, 28.0, gap=(18.0, 22.0))
    assert not phases.on_given_up(20.0, 10.0, 150.0, [0])
    assert phases.active is first
    assert revisits.summary(phases.rounds)["round_replans"] == 0


def _wall_x(
    revisits: Revisits, echoes: EchoMap, x: float, gap: tuple[float, float] = (0.0, 0.0)
) -> None:
    """A confirmed wall along x (north-south), from y = -3 to 43, beyond the 2 m fence, open
    over ``gap`` (y from, to)."""
    for k in range(-12, 173):
        y = k * 0.25
        if gap[0] < y < gap[1]:
            continue
        for _ in range(2):
            revisits.echo(x, y)
            echoes.add(x, y)


def test_replans_stop_at_the_budget_and_a_stall_is_kept_out_of_later_plans() -> None:
    """GIVEN revisit.max_replans = 1 WHEN round 1 gives a waypoint up twice THEN only the first
    plans it again; a leg that ran out of time marks its end as a stall on the map (which later
    plans keep out of) even with the budget spent."""
    config = B1Config(revisit=RevisitConfig(max_replans=1, stall_radius_m=1.0))
    phases, revisits = _round_one(config)
    assert phases.on_given_up(20.0, 10.0, 150.0, [0])
    again = phases.active
    assert not phases.on_given_up(20.0, 10.0, 160.0, [0], (30.0, 20.0))
    assert phases.active is again
    assert revisits.map.stalls == [(30.0, 20.0)]
    assert revisits.summary(phases.rounds)["round_replans"] == 1


def test_the_lanes_and_an_escape_are_not_planned_again() -> None:
    """GIVEN the main lanes flying, then an escape under way WHEN a waypoint is given up THEN
    nothing is planned again: replans are for revisit rounds."""
    revisits = Revisits.for_mission(SPEC, REPLANS_ON, radius_m=1.0)
    assert revisits is not None
    main = Mission(((20.0, 35.0),), (20.0, 5.0), 0.8, MissionConfig(), clearance_m=3.0)
    phases = Phases(main, revisits)
    assert not phases.on_given_up(20.0, 10.0, 50.0, [0], (20.0, 35.0))
    assert revisits.map.stalls == []
    phases, _ = _escaping(revisits)
    escape = phases.active
    assert not phases.on_given_up(20.0, 10.0, 101.0, [0])
    assert phases.active is escape


PASSAGE_ON = B1Config(revisit=RevisitConfig(passage_safety_m=1.25))
"""Legs that thread a passage decided at d_s 1.25 m (the default)."""


def _echo_beside(
    echoes: EchoMap, a: tuple[float, float], b: tuple[float, float], off: float
) -> None:
    """A confirmed echo ``off`` metres to the left of the middle of the segment a-b."""
    mx, my = (a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0
    length = math.dist(a, b)
    nx, ny = -(b[1] - a[1]) / length, (b[0] - a[0]) / length
    for _ in range(2):
        echoes.add(mx + off * nx, my + off * ny)


def test_a_rounds_leg_that_threads_a_passage_is_decided_at_the_passage_safety_distance() -> None:
    """GIVEN revisit.passage_safety_m = 1.25 (r_r 1 m, d_s 2 m) and round 1 under way WHEN a
    confirmed echo lies 2.6 m beside the leg to the current waypoint (within r_rs = 3 m, not
    within r_r + 1.25 = 2.25 m) THEN the leg's DECIDEs ask for d_s 1.25 m, and the round gives
    a waypoint up only within 2.25 m of an echo; with nothing near the leg, with the echo
    1.8 m beside it (the leg runs into what VFH+ must go round), with passage_safety_m = 0,
    under a 10 deg cone, and on the lanes, the session's d_s (None)."""
    revisits = Revisits.for_mission(SPEC, PASSAGE_ON, radius_m=1.0)
    assert revisits is not None
    _fly(revisits, [4.0, 12.0])
    main = _done_mission()
    phases = Phases(main, revisits)
    assert phases.leg_safety_m(12.0, 40.0) is None  # the lanes
    assert phases.on_done(12.0, 40.0, 100.0)
    round_1 = phases.active
    assert round_1.clearance_m == 2.25
    here = (12.0, 40.0)
    target = round_1.current
    assert target is not None and math.dist(here, target) > 2.0
    assert phases.leg_safety_m(*here) is None  # nothing near the leg
    _echo_beside(round_1.echoes, here, target, 2.6)
    assert phases.leg_safety_m(*here) == 1.25
    _echo_beside(round_1.echoes, here, target, 1.8)
    assert phases.leg_safety_m(*here) is None
    off = B1Config(revisit=RevisitConfig(passage_safety_m=0.0))
    for config, beam_deg in ((off, 0.0), (PASSAGE_ON, 10.0)):
        phases, _ = _round_one(config, beam_deg)
        round_1 = phases.active
        assert round_1.clearance_m == 3.0
        target = round_1.current
        assert target is not None
        _echo_beside(round_1.echoes, here, target, 2.6)
        assert phases.leg_safety_m(*here) is None
