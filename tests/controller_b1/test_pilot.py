"""controller_b1.pilot: the sensing and avoidance state machine, stepped by hand."""

from __future__ import annotations

import itertools
import math

import pytest

from controller_b1.drivers import Ping, VehicleState
from controller_b1.geo import signed_diff_deg
from controller_b1.pilot import Command, Mode, MotionConfig, Pilot
from controller_b1.sweep import SweepConfig

TARGET = (0.0, 100.0)


def _state(x: float = 0.0, y: float = 0.0, heading: float = 0.0) -> VehicleState:
    return VehicleState(0.0, x, y, heading, 0.0, 0.0)


PAPER_MOTION = MotionConfig(confirm_radius_m=0.0, guard_radius_m=0.0)
"""The paper's rules: act on every echo at once, decide only after a sweep."""
PAPER_SWEEP = SweepConfig(danger_half_width_deg=0.0, look_half_width_deg=0.0)
"""The paper's danger sweep, the +-14 deg fan, and no look before setting off."""


def _pilot(motion: MotionConfig = PAPER_MOTION, sweep: SweepConfig = PAPER_SWEEP) -> Pilot:
    pilot = Pilot(motion, sweep)
    pilot.start()
    return pilot


def _complete_sweep(pilot: Pilot, echo_m: float | None = 12.0) -> int:
    """Point the vehicle exactly where the pilot asks and ping until it wants a decision."""
    pings = 0
    while not pilot.decision_wanted:
        command = pilot.command(_state(), TARGET, 100.0)
        assert command.speed_mps == 0.0 and command.heading_deg is not None
        aimed = _state(heading=command.heading_deg)
        assert pilot.command(aimed, TARGET, 100.0).ping
        pilot.observe(Ping(0.0, command.heading_deg, echo_m), aimed, TARGET)
        pings += 1
        assert pings < 1000
    return pings


def test_cruise_heads_for_the_target_at_cruise_speed() -> None:
    command = _pilot().command(_state(), TARGET, 100.0)
    assert command.heading_deg == 0.0
    assert command.speed_mps == pytest.approx(0.8)
    assert command.ping


def test_a_large_heading_error_turns_on_the_spot_first() -> None:
    command = _pilot().command(_state(heading=90.0), TARGET, 100.0)
    assert command.speed_mps == 0.0 and command.heading_deg == 0.0


def test_a_new_course_beyond_the_turn_in_place_angle_is_looked_along_first() -> None:
    """GIVEN a vehicle heading east and a target due north WHEN it cruises THEN it hovers and
    pings +-40 deg round north in 2 deg steps from the east end (41 pings), turns back onto the
    course and sets off; an echo 4 m off the course's side in that fan (inside the danger range)
    starts a sweep."""
    pilot = _pilot(PAPER_MOTION, SweepConfig(danger_half_width_deg=0.0))
    aims = []
    heading = 90.0
    while pilot.mode != Mode.CRUISE or not aims:
        command = pilot.command(_state(heading=heading), TARGET, 100.0)
        assert command.heading_deg is not None
        if pilot.mode == Mode.CRUISE:
            break
        assert command.speed_mps == 0.0 and pilot.mode == Mode.SURVEY
        heading = command.heading_deg
        aims.append(round(heading, 6))
        pilot.observe(Ping(0.0, heading, None), _state(heading=heading), TARGET)
        assert len(aims) < 100
    assert aims == [round((40.0 - 2.0 * k) % 360.0, 6) for k in range(41)]
    # The fan ends 40 deg off the course, beyond the turn-in-place angle: it turns back onto the
    # course on the spot without looking again, then sets off.
    command = pilot.command(_state(heading=heading), TARGET, 100.0)
    assert pilot.mode == Mode.CRUISE and command.speed_mps == 0.0 and command.heading_deg == 0.0
    assert pilot.command(_state(heading=0.0), TARGET, 100.0).speed_mps > 0.0
    # An echo inside the danger range, on the side of the new course, starts a sweep.
    pilot = _pilot(PAPER_MOTION, SweepConfig(danger_half_width_deg=0.0))
    command = pilot.command(_state(heading=90.0), TARGET, 100.0)
    pilot.observe(Ping(0.0, 20.0, 4.0), _state(heading=20.0), TARGET)
    assert pilot.mode == Mode.SWEEP


def test_an_unseen_corridor_ahead_is_looked_along_once_a_metre() -> None:
    """GIVEN a vehicle cruising on course WHEN the loop says the corridor ahead has a cell no ping
    crossed THEN it hovers and pings the +-40 deg look fan round the course, then cruises on;
    the same report within 1 m of that look does not look again, 1.5 m further on it does."""
    pilot = _pilot(PAPER_MOTION, SweepConfig(danger_half_width_deg=0.0))
    assert pilot.command(_state(), TARGET, 100.0).speed_mps > 0.0
    pilot.unseen_ahead = True
    pings = 0
    while True:
        command = pilot.command(_state(), TARGET, 100.0)
        if pilot.mode == Mode.CRUISE:
            break
        assert command.speed_mps == 0.0 and command.heading_deg is not None
        pilot.observe(Ping(0.0, command.heading_deg, None), _state(heading=0.0), TARGET)
        pings += 1
        assert pings < 100
    assert pings == 41 and command.speed_mps > 0.0
    assert pilot.command(_state(y=0.9), TARGET, 100.0).speed_mps > 0.0
    pilot.command(_state(y=1.5), TARGET, 100.0)
    assert pilot.mode == Mode.SURVEY


def test_a_look_for_an_echo_b2_may_have_forgotten_reaches_as_far_as_the_loop_asks() -> None:
    """GIVEN a vehicle cruising north WHEN the loop reports the corridor ahead holds an echo B2
    may have forgotten, with a look of +-80 deg THEN the look's fan spans +-80 deg (81 pings at
    2 deg), not the +-40 deg of an unseen corridor, and it ends cruising."""
    pilot = _pilot(PAPER_MOTION, SweepConfig(danger_half_width_deg=0.0))
    assert pilot.command(_state(), TARGET, 100.0).speed_mps > 0.0
    pilot.unseen_ahead = True
    pilot.look_half_width_deg = 80.0
    bearings = []
    while True:
        command = pilot.command(_state(), TARGET, 100.0)
        if pilot.mode == Mode.CRUISE:
            break
        assert command.speed_mps == 0.0 and command.heading_deg is not None
        bearings.append(command.heading_deg)
        pilot.observe(Ping(0.0, command.heading_deg, None), _state(heading=0.0), TARGET)
        assert len(bearings) < 200
    assert len(bearings) == 81
    assert min(signed_diff_deg(b, 0.0) for b in bearings) == pytest.approx(-80.0)
    assert max(signed_diff_deg(b, 0.0) for b in bearings) == pytest.approx(80.0)


def test_a_danger_echo_met_by_a_look_far_off_the_course_is_swept_around_first() -> None:
    """GIVEN a vehicle looking along north with a +-80 deg fan WHEN its first ping, 80 deg to
    the left, meets an echo 2 m away (inside the 5 m danger range) THEN the danger sweep starts
    with the paper's +-14 deg fan round that echo's bearing and then sweeps +-45 deg round the
    course, so B2 sees the obstacle that called the sweep more than once."""
    pilot = _pilot(PAPER_MOTION, SweepConfig())
    pilot.command(_state(), TARGET, 100.0)
    pilot.unseen_ahead = True
    pilot.look_half_width_deg = 80.0
    command = pilot.command(_state(), TARGET, 100.0)
    assert pilot.mode == Mode.SURVEY and command.heading_deg == pytest.approx(280.0)
    pilot.observe(Ping(0.0, 280.0, 2.0), _state(heading=280.0), TARGET)
    assert pilot.mode == Mode.SWEEP
    swept = []
    while not pilot.decision_wanted:
        command = pilot.command(_state(heading=swept[-1] if swept else 280.0), TARGET, 100.0)
        assert command.heading_deg is not None
        swept.append(command.heading_deg)
        pilot.observe(Ping(0.0, command.heading_deg, None), _state(heading=swept[-1]), TARGET)
        assert len(swept) < 300
    first = [signed_diff_deg(b, 280.0) for b in swept[:29]]
    assert min(first) == pytest.approx(-14.0) and max(first) == pytest.approx(14.0)
    rest = [signed_diff_deg(b, 0.0) for b in swept[29:]]
    assert (
        len(rest) == 91 and min(rest) == pytest.approx(-45.0) and max(rest) == pytest.approx(45.0)
    )


def test_a_look_turns_only_once_the_vehicle_has_stopped() -> None:
    """GIVEN a vehicle cruising north at 0.6 m/s WHEN a look starts (the corridor ahead is
    unseen) THEN it holds its heading at zero speed without pinging while it still coasts, and
    turns to the fan's first bearing once its speed is below 5 cm/s."""
    pilot = _pilot(PAPER_MOTION, SweepConfig(danger_half_width_deg=0.0))
    pilot.unseen_ahead = True
    moving = VehicleState(0.0, 0.0, 0.0, 10.0, 0.6, 0.0)
    command = pilot.command(moving, TARGET, 100.0)
    assert pilot.mode == Mode.SURVEY
    assert command == Command(0.0, 10.0, False)
    stopped = VehicleState(3.0, 0.0, 1.0, 10.0, 0.04, 0.0)
    command = pilot.command(stopped, TARGET, 100.0)
    assert command.speed_mps == 0.0 and command.heading_deg == pytest.approx(40.0)


def _look_with_lag(sweep: SweepConfig) -> tuple[int, list[float]]:
    """A look along a course 90 deg off the heading, flown by a heading hold that lags (first
    order, 1 s) and pinged wherever the pilot asks; returns the control steps it took and the
    bearings pinged."""
    pilot = _pilot(PAPER_MOTION, sweep)
    heading, pinged = 90.0, []
    for step in range(2000):
        state = VehicleState(0.1 * step, 0.0, 0.0, heading, 0.0, 0.0)
        command = pilot.command(state, TARGET, 100.0)
        if pilot.mode == Mode.CRUISE and pinged:
            return step, pinged
        assert command.heading_deg is not None
        heading += 0.1 * signed_diff_deg(command.heading_deg, heading)
        if command.ping:
            pinged.append(heading % 360.0)
            pilot.observe(Ping(0.1 * step, heading, None), state, TARGET)
    raise AssertionError("the look never ended")


def test_a_look_leads_a_lagging_heading_hold_through_its_fan() -> None:
    """GIVEN a heading hold that lags (1 s) WHEN the vehicle looks along a new course THEN the
    look turns on through its +-40 deg fan with a lead, pinging each 2 deg bearing as the
    heading passes it, in about half the time it takes stopping on every bearing (16.4 s
    against 32.5 s, the initial turn to the fan included); every 2 deg
    of the fan still has its ping."""
    sweep = SweepConfig(danger_half_width_deg=0.0)
    led, pinged = _look_with_lag(sweep)
    stopping, _ = _look_with_lag(SweepConfig(danger_half_width_deg=0.0, max_lead_steps=0))
    assert led < 0.6 * stopping
    assert len(pinged) == 41
    for k in range(41):
        bearing = (40.0 - 2.0 * k) % 360.0
        assert min(abs(signed_diff_deg(p, bearing)) for p in pinged) <= 2.0


def test_a_look_never_snaps_back_onto_a_bearing_an_overshooting_hold_has_passed() -> None:
    """GIVEN the realistic profile's heading hold (second order, 1 s, 10 % overshoot, heading
    noise; the sim's own model) and a lead already grown to its longest by earlier sweeps WHEN
    the vehicle looks along a course 90 deg off THEN, once the fan's first bearing is pinged,
    the commanded heading only ever moves on through the fan: each next bearing counts as
    approached when the heading reached the last one turning this way. (Resetting that
    snapped the command back onto each bearing the heading had just overshot: this look took
    16.3 s against 10.5 s, and looks in a realistic mission about 24 s.) All 41 bearings are
    pinged, within 15 s."""
    from sim.vehicle import SimVehicle, VehicleConfig

    hold = VehicleConfig(
        heading_time_constant_s=1.0, heading_overshoot_pct=10.0, heading_noise_sd_deg=0.5
    )
    pilot = _pilot(PAPER_MOTION, SweepConfig(danger_half_width_deg=0.0))
    pilot._lead = pilot.sweep.max_lead_steps
    vehicle = SimVehicle(hold, 0.0, 0.0, 90.0, 0.0, seed=3)
    commands, pings, t = [], 0, 0.0
    while pilot.mode != Mode.CRUISE or not pings:
        state = vehicle.state()
        command = pilot.command(state, TARGET, 100.0)
        if pilot.mode == Mode.CRUISE:
            break
        assert command.heading_deg is not None and t < 15.0
        if pings:
            commands.append(command.heading_deg)
        vehicle.command(0.0, command.heading_deg)
        for _ in range(5):
            t += 0.02
            vehicle.step(0.02, t)
        if command.ping:
            pilot.observe(Ping(t, state.heading_deg, None), state, TARGET)
            pings += 1
    assert pings == 41
    assert all(signed_diff_deg(b, a) <= 1e-9 for a, b in itertools.pairwise(commands))


def test_speed_brakes_into_the_waypoint() -> None:
    command = _pilot().command(_state(), TARGET, 0.2)
    assert command.speed_mps == pytest.approx((2 * 0.1 * 0.2) ** 0.5)


def test_an_echo_in_detection_range_slows_down_and_sweeps() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 10.0), _state(), TARGET)
    assert pilot.mode == "survey"
    command = pilot.command(_state(), TARGET, 100.0)
    assert command.heading_deg == pytest.approx(346.0)
    assert 0.0 < command.speed_mps <= 0.3


def test_a_survey_fan_without_echoes_returns_to_cruise() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 10.0), _state(), TARGET)
    for _ in range(29):
        command = pilot.command(_state(), TARGET, 100.0)
        assert command.heading_deg is not None
        pilot.observe(
            Ping(0.0, command.heading_deg, None), _state(heading=command.heading_deg), TARGET
        )
    pilot.command(_state(), TARGET, 100.0)
    assert pilot.mode == "cruise"


def test_danger_range_hovers_sweeps_29_directions_then_asks_for_a_decision() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    assert pilot.mode == "sweep" and pilot.episode == 1
    assert _complete_sweep(pilot) == 29
    assert pilot.command(_state(), TARGET, 100.0).speed_mps == 0.0


def test_a_dropout_pings_the_same_bearing_again() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    first = pilot.command(_state(), TARGET, 100.0).heading_deg
    pilot.observe(None, _state(heading=first or 0.0), TARGET)
    assert pilot.command(_state(), TARGET, 100.0).heading_deg == first


def test_an_answer_is_flown_for_one_step_then_the_pilot_decides_again() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(267.5, "avoiding", _state())
    assert pilot.mode == "avoid"
    command = pilot.command(_state(heading=267.5), TARGET, 100.0)
    assert command.heading_deg == 267.5 and command.speed_mps == pytest.approx(0.4)
    pilot.command(_state(x=-2.0, heading=267.5), TARGET, 100.0)
    assert pilot.mode == "sweep" and not pilot.decision_wanted
    assert pilot.episode == 1  # still the same avoidance


def test_avoiding_pings_on_every_step_and_acts_only_on_echoes_along_its_heading() -> None:
    """GIVEN an avoiding answer 165 deg round from the heading WHEN the vehicle turns onto it
    THEN it hovers and pings on every step of the turn; a confirmed echo 2 m away at 300 deg
    (the obstacle it turns away from) starts no sweep; 1 deg off the heading once turned (a
    lagging autopilot) it still pings; and a confirmed echo 1.6 m along the heading sweeps."""
    pilot = _pilot(MotionConfig())
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    pilot.observe(Ping(0.1, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(135.0, "avoiding", _state(heading=330.0))
    for heading in (330.0, 300.0):
        command = pilot.command(_state(heading=heading), TARGET, 100.0)
        assert command.ping and command.speed_mps == 0.0 and command.heading_deg == 135.0
        pilot.observe(Ping(0.0, heading, 2.0), _state(heading=heading), TARGET)
        assert pilot.mode == Mode.AVOID
    command = pilot.command(_state(heading=134.0), TARGET, 100.0)
    assert command.ping and command.speed_mps > 0.0
    pilot.observe(Ping(0.0, 134.0, 1.6), _state(heading=134.0), TARGET)
    assert pilot.mode == Mode.AVOID  # one echo is a candidate
    pilot.observe(Ping(0.1, 134.0, 1.6), _state(heading=134.0), TARGET)
    assert pilot.mode == Mode.SWEEP


def _stepping_on_own(pilot: Pilot) -> None:
    """Blocked, then B1's own step north (an escape's, reach 2.35 m), turned onto it."""
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    pilot.observe(Ping(0.1, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(None, "blocked", _state())
    _complete_sweep(pilot)
    pilot.step_on_own(0.0, _state(), 2.35, 0.5)
    assert pilot.mode == Mode.AVOID
    command = pilot.command(_state(), TARGET, 100.0)
    assert command.ping and command.speed_mps > 0.0 and command.heading_deg == 0.0


def test_b1s_own_step_treats_only_an_echo_within_its_reach_as_danger() -> None:
    """GIVEN B1 stepping north on its own (B2 answered "blocked") WHEN the ping ahead meets an
    echo 4.3 m off twice (inside the 5 m danger range, beyond the step's 2.35 m) THEN the step
    goes on; an echo 2.0 m ahead, twice, sweeps; and once B2 answers with a heading of its own
    the 4.3 m echo is danger again."""
    pilot = _pilot(MotionConfig())
    _stepping_on_own(pilot)
    for t in (0.0, 0.1):
        pilot.observe(Ping(t, 0.0, 4.3), _state(), TARGET)
        assert pilot.mode == Mode.AVOID
    for t in (0.2, 0.3):
        pilot.observe(Ping(t, 0.0, 2.0), _state(), TARGET)
    assert pilot.mode == Mode.SWEEP
    pilot = _pilot(MotionConfig())
    _stepping_on_own(pilot)
    pilot.on_answer(0.0, "avoiding", _state())
    for t in (0.0, 0.1):
        pilot.observe(Ping(t, 0.0, 4.3), _state(), TARGET)
    assert pilot.mode == Mode.SWEEP


def test_b1s_own_step_goes_only_as_far_as_it_was_checked() -> None:
    """GIVEN B1 stepping north on its own, checked for 0.5 m WHEN the vehicle has gone 0.4 m
    THEN it still steps; at 0.55 m it sweeps again (a step of B2's goes on to 2 m)."""
    pilot = _pilot(MotionConfig())
    _stepping_on_own(pilot)
    assert pilot.command(_state(y=0.4), TARGET, 100.0).speed_mps > 0.0
    assert pilot.mode == Mode.AVOID
    pilot.command(_state(y=0.55), TARGET, 100.0)
    assert pilot.mode == Mode.SWEEP


def test_blocked_hovers_and_sweeps_the_whole_circle_before_asking_again() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(None, "blocked", _state())
    assert pilot.mode == "blocked" and pilot.desired_deg is None
    assert _complete_sweep(pilot) == 72


def test_a_free_answer_with_a_clear_beam_returns_to_cruise() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(0.0, "free", _state(heading=300.0))
    pilot.observe(Ping(0.0, 0.0, None), _state(heading=0.0), TARGET)
    assert pilot.mode == "cruise"


def test_a_free_answer_with_danger_ahead_sweeps_again() -> None:
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(0.0, "free", _state(heading=300.0))
    pilot.observe(Ping(0.0, 0.0, 3.0), _state(heading=0.0), TARGET)
    assert pilot.mode == "sweep"


def test_danger_beyond_the_leg_end_surveys_on_instead_of_hovering() -> None:
    """GIVEN an echo 4 m ahead, inside the 5 m danger range WHEN the loop says it lies beyond
    the waypoint by r_rs THEN cruising it only surveys (moving on at survey speed), and
    avoiding on a free answer it returns to cruise; avoiding on B2's own heading, and with no
    such word from the loop, it is danger as before: a hover and a sweep."""
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET, beyond_leg=True)
    assert pilot.mode == Mode.SURVEY
    assert pilot.command(_state(), TARGET, 100.0).speed_mps > 0.0
    pilot = _pilot()
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(0.0, "free", _state(heading=300.0))
    pilot.observe(Ping(0.0, 0.0, 3.0), _state(heading=0.0), TARGET, beyond_leg=True)
    assert pilot.mode == Mode.CRUISE
    pilot.observe(Ping(0.0, 0.0, 3.0), _state(heading=0.0), TARGET)
    assert pilot.mode == Mode.SWEEP
    _complete_sweep(pilot)
    pilot.on_answer(20.0, "avoiding", _state(heading=300.0))
    pilot.observe(Ping(0.0, 20.0, 3.0), _state(heading=20.0), TARGET, beyond_leg=True)
    assert pilot.mode == Mode.SWEEP


def test_hold_hovers_with_no_heading() -> None:
    pilot = _pilot()
    pilot.on_hold("no fresh HEADING")
    command = pilot.command(_state(), TARGET, 100.0)
    assert (command.speed_mps, command.heading_deg, command.ping) == (0.0, None, False)
    assert pilot.hold_reason == "no fresh HEADING"


def test_cruise_weaves_the_beam_across_the_corridor() -> None:
    """GIVEN a clear sea WHEN cruising north THEN successive pings aim 0, 3, 6, 9, 6, ... -9 deg
    off the course, so the beam samples the vehicle's own width ahead."""
    pilot = _pilot()
    offsets = []
    for _ in range(13):
        command = pilot.command(_state(), TARGET, 100.0)
        assert command.heading_deg is not None
        offsets.append(round((command.heading_deg + 180.0) % 360.0 - 180.0, 6))
        aimed = _state(heading=command.heading_deg)  # an exact autopilot
        pilot.observe(Ping(0.0, command.heading_deg, None), aimed, TARGET)
    assert offsets == [0, 3, 6, 9, 6, 3, 0, -3, -6, -9, -6, -3, 0]
    straight = Pilot(MotionConfig(cruise_weave_deg=0.0), SweepConfig())
    straight.start()
    assert straight.command(_state(), TARGET, 100.0).heading_deg == 0.0


def test_the_weave_waits_for_a_lagging_heading() -> None:
    """GIVEN a heading hold that closes a quarter of its error per ping
    WHEN cruising north THEN each step is held until the heading is within 1.5 deg of it, so
    the beam still reaches +-9 deg (a weave of one step per ping whatever the heading would
    be averaged away by the lag)."""
    pilot = _pilot()
    heading, offsets = 0.0, []
    for _ in range(36):
        command = pilot.command(_state(heading=heading), TARGET, 100.0)
        assert command.heading_deg is not None
        aim = (command.heading_deg + 180.0) % 360.0 - 180.0
        offsets.append(round(aim, 6))
        heading += (aim - heading) / 4.0
        pilot.observe(Ping(0.0, heading % 360.0, None), _state(heading=heading), TARGET)
    # Each step is held until a ping finds the heading within 1.5 deg of it (three or four
    # pings here), then the next: the weave still reaches +-9 deg.
    assert offsets[:12] == [0, 3, 3, 3, 6, 6, 6, 6, 9, 9, 9, 9]
    assert max(offsets) == 9 and min(offsets) == -9


def test_modes_keep_the_strings_trajectory_readers_know() -> None:
    """``trajectory.csv``'s readers (sim.report, the fault tests) match these strings; the enum
    compares equal to them and its value is what gets written."""
    assert [mode.value for mode in Mode] == [
        "cruise",
        "survey",
        "sweep",
        "avoid",
        "blocked",
        "hold",
        "done",
    ]
    assert Mode.HOLD == "hold" and Mode("avoid") is Mode.AVOID


def test_one_spurious_echo_costs_one_ping_along_its_bearing_and_no_sweep() -> None:
    pilot = _pilot(MotionConfig())
    pilot.observe(Ping(0.0, 3.0, 4.0), _state(), TARGET)  # inside the danger range
    assert pilot.mode == Mode.CRUISE
    command = pilot.command(_state(), TARGET, 100.0)
    assert command.heading_deg == pytest.approx(3.0) and command.ping  # looks again there
    pilot.observe(Ping(0.0, 3.0, None), _state(heading=3.0), TARGET)
    assert pilot.mode == Mode.CRUISE and not pilot.decision_wanted


def test_a_repeated_echo_inside_the_danger_range_starts_the_sweep_one_ping_later() -> None:
    pilot = _pilot(MotionConfig())
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    assert pilot.mode == Mode.CRUISE
    pilot.observe(Ping(0.1, 0.0, 3.95), _state(y=0.05), TARGET)
    assert pilot.mode == Mode.SWEEP


def test_an_echo_somewhere_else_replaces_the_candidate_instead_of_confirming_it() -> None:
    pilot = _pilot(MotionConfig())
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    pilot.observe(Ping(0.1, 0.0, 12.0), _state(), TARGET)  # 8 m further: not the same place
    assert pilot.mode == Mode.CRUISE
    pilot.observe(Ping(0.2, 0.0, 12.1), _state(), TARGET)
    assert pilot.mode == Mode.SURVEY


def test_guarded_cruise_asks_every_step_and_turns_onto_an_avoiding_answer() -> None:
    pilot = _pilot(MotionConfig(guard_period_s=0.0))
    pilot.guarded = True
    command = pilot.command(_state(), TARGET, 100.0)
    assert pilot.decision_wanted and command.speed_mps > 0.0  # it keeps moving meanwhile
    pilot.on_answer(0.0, "free", _state())
    assert pilot.mode == Mode.CRUISE
    pilot.command(_state(), TARGET, 100.0)
    pilot.on_answer(40.0, "avoiding", _state())
    assert pilot.mode == Mode.AVOID and pilot.desired_deg == 40.0
    pilot.command(_state(heading=40.0), TARGET, 100.0)
    assert pilot.decision_wanted and pilot.travel_deg == 40.0
    pilot.on_answer(55.0, "avoiding", _state(heading=40.0))
    assert pilot.mode == Mode.AVOID and pilot.desired_deg == 55.0


def test_a_guarded_answer_far_off_the_heading_is_looked_along_before_it_is_flown() -> None:
    """GIVEN guarded cruise with looks on WHEN B2 answers a heading 80 deg off the vehicle's
    THEN the vehicle hovers and pings the +-40 deg look fan round that heading (41 pings, no
    guarded decision cutting it short), then cruises; the same answer from the same place is
    then flown (AVOID) without a second look. No sweep came before a guarded answer, so the beam
    may never have been along it."""
    pilot = _pilot(
        MotionConfig(confirm_radius_m=0.0, guard_period_s=0.0),
        SweepConfig(danger_half_width_deg=0.0),
    )
    pilot.guarded = True
    pilot.command(_state(), TARGET, 100.0)
    assert pilot.decision_wanted
    pilot.on_answer(80.0, "avoiding", _state())
    assert pilot.mode == Mode.SURVEY
    aims = []
    while pilot.mode == Mode.SURVEY:
        command = pilot.command(_state(), TARGET, 100.0)
        assert not pilot.decision_wanted and command.speed_mps == 0.0
        assert command.heading_deg is not None
        aims.append(round(command.heading_deg, 6))
        pilot.observe(Ping(0.0, command.heading_deg, None), _state(), TARGET)
        assert len(aims) < 100
    assert aims == [round(40.0 + 2.0 * k, 6) for k in range(41)]
    assert pilot.mode == Mode.CRUISE
    pilot.command(_state(), TARGET, 100.0)
    pilot.on_answer(80.0, "avoiding", _state())
    assert pilot.mode == Mode.AVOID and pilot.desired_deg == 80.0


def _look_fan(pilot: Pilot, heading: float) -> tuple[list[float], Command]:
    """The bearings a look pings, hovering at the origin, from the next command on until it
    ends; and the first command after it."""
    aims = []
    while True:
        command = pilot.command(_state(heading=heading), TARGET, 100.0)
        if pilot.mode != Mode.SURVEY:
            return aims, command
        assert command.speed_mps == 0.0 and command.heading_deg is not None
        aims.append(round(command.heading_deg, 6))
        pilot.observe(Ping(0.0, command.heading_deg, None), _state(heading=heading), TARGET)
        assert len(aims) < 200


def test_a_look_is_made_again_from_the_same_place_only_when_it_must_reach_wider() -> None:
    """GIVEN a guarded answer of 80 deg looked along with the +-40 deg fan, then flown (AVOID)
    WHEN the loop reports, from the same place, a cell of the corridor along 80 deg that needs
    a look 64 deg wide THEN the vehicle hovers and pings 16 to 144 deg before moving (the +-40
    deg look had stood for it, and a vehicle set off past a C's arm 50 deg off its heading, 1.4 m
    away, that no ping had reached); a report wanting 55 deg, within 15 deg of the last fan, is
    flown without a look."""
    pilot = _pilot(
        MotionConfig(confirm_radius_m=0.0, guard_period_s=0.0),
        SweepConfig(danger_half_width_deg=0.0),
    )
    pilot.guarded = True
    pilot.command(_state(), TARGET, 100.0)
    pilot.on_answer(80.0, "avoiding", _state())
    aims, _ = _look_fan(pilot, 0.0)
    assert aims == [round(40.0 + 2.0 * k, 6) for k in range(41)]
    pilot.on_answer(80.0, "avoiding", _state())
    assert pilot.mode == Mode.AVOID
    pilot.unseen_ahead, pilot.look_half_width_deg = True, 55.0
    command = pilot.command(_state(heading=80.0), TARGET, 100.0)
    assert pilot.mode == Mode.AVOID and command.heading_deg == 80.0 and command.speed_mps > 0.0
    pilot.unseen_ahead, pilot.look_half_width_deg = True, 64.0
    aims, command = _look_fan(pilot, 80.0)
    assert aims == [round(16.0 + 2.0 * k, 6) for k in range(65)]
    assert pilot.mode == Mode.AVOID and pilot.desired_deg == 80.0
    assert command.heading_deg == 80.0 and command.speed_mps > 0.0


def test_a_guarded_survey_asks_while_it_moves_and_keeps_surveying_on_a_free_answer() -> None:
    """GIVEN a survey (an echo 10 m ahead) beside a confirmed obstacle WHEN it moves on
    THEN it asks B2 while moving at survey speed; "free" keeps the survey, "avoiding" turns
    onto VFH+'s heading (surveying alongside a wall, it would otherwise graze it)."""
    pilot = _pilot(MotionConfig(confirm_radius_m=0.0, guard_radius_m=7.0, guard_period_s=0.0))
    command = pilot.command(_state(), TARGET, 100.0)
    pilot.observe(Ping(0.0, command.heading_deg or 0.0, 10.0), _state(), TARGET)
    assert pilot.mode == Mode.SURVEY
    pilot.guarded = True
    command = pilot.command(_state(), TARGET, 100.0)
    assert pilot.decision_wanted and command.speed_mps > 0.0
    pilot.on_answer(0.0, "free", _state())
    assert pilot.mode == Mode.SURVEY
    pilot.command(_state(), TARGET, 100.0)
    pilot.on_answer(300.0, "avoiding", _state())
    assert pilot.mode == Mode.AVOID and pilot.desired_deg == 300.0


def test_guarded_motion_decides_once_per_guard_period() -> None:
    pilot = _pilot(MotionConfig(guard_period_s=0.3))
    pilot.guarded = True
    asked = []
    for k in range(10):
        state = VehicleState(0.1 * k, 0.0, 0.0, 0.0, 0.0, 0.0)
        pilot.command(state, TARGET, 100.0)
        asked.append(pilot.decision_wanted)
        if pilot.decision_wanted:
            pilot.on_answer(0.0, "free", state)
    assert asked == [True, False, False, True, False, False, True, False, False, True]


def test_unguarded_cruise_never_asks() -> None:
    pilot = _pilot(MotionConfig())
    for _ in range(10):
        pilot.command(_state(), TARGET, 100.0)
    assert not pilot.decision_wanted


def _lagging_sweep_time(motion: MotionConfig, sweep: SweepConfig) -> float:
    """Seconds a danger sweep takes with a heading hold that closes 20 % of its error per 0.1 s
    step (a first-order lag of about 0.5 s), pinging every step the pilot asks."""
    pilot = _pilot(motion, sweep)
    heading, t = 0.0, 0.0
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    while not pilot.decision_wanted:
        state = VehicleState(t, 0.0, 0.0, heading % 360.0, 0.0, 0.0)
        command = pilot.command(state, TARGET, 100.0)
        assert command.heading_deg is not None
        if command.ping:
            pilot.observe(Ping(t, heading % 360.0, 12.0), state, TARGET)
        heading += 0.2 * signed_diff(command.heading_deg, heading)
        t += 0.1
        assert t < 1000.0
    return t


def signed_diff(a: float, b: float) -> float:
    return (a - b + 180.0) % 360.0 - 180.0


def test_a_lagging_autopilot_sweeps_with_a_lead_instead_of_creeping_up_on_each_bearing() -> None:
    no_lead = _lagging_sweep_time(PAPER_MOTION, SweepConfig(max_lead_steps=0))
    lead = _lagging_sweep_time(PAPER_MOTION, SweepConfig())
    assert lead < 0.5 * no_lead


def test_a_sweep_under_a_10_degree_beam_pings_every_5_degrees() -> None:
    """GIVEN the default sweep (+-45 deg round the heading) WHEN a danger echo starts it under a
    10 deg beam THEN 19 pings, 5 deg apart, against 91 under an exact ray; a look is 17 pings
    (+-40 deg) instead of 41."""
    counts = {}
    for beam in (0.0, 10.0):
        pilot = Pilot(MotionConfig(confirm_radius_m=0.0), SweepConfig(), beam_width_deg=beam)
        pilot.start()
        pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
        assert pilot.mode == Mode.SWEEP
        counts[beam] = _complete_sweep(pilot)
    assert counts == {0.0: 91, 10.0: 19}
    looks = {}
    for beam in (0.0, 10.0):
        pilot = Pilot(PAPER_MOTION, SweepConfig(danger_half_width_deg=0.0), beam_width_deg=beam)
        pilot.start()
        heading, aims = 90.0, []
        while True:
            command = pilot.command(_state(heading=heading), TARGET, 100.0)
            if pilot.mode == Mode.CRUISE:
                break
            assert command.heading_deg is not None
            heading = command.heading_deg
            aims.append(heading)
            pilot.observe(Ping(0.0, heading, None), _state(heading=heading), TARGET)
            assert len(aims) < 100
        looks[beam] = len(aims)
    assert looks == {0.0: 41, 10.0: 17}


def _surveying(pilot: Pilot) -> None:
    """Cruise into a survey: an echo 10 m ahead, confirmed by the next ping."""
    pilot.observe(Ping(0.0, 0.0, 10.0), _state(), TARGET)
    pilot.observe(Ping(0.1, 0.0, 10.0), _state(), TARGET)
    assert pilot.mode == Mode.SURVEY


def test_an_echo_a_survey_met_alone_is_pinged_again_from_where_the_vehicle_avoids() -> None:
    """GIVEN a survey fan whose last ping met a rock alone, 5.1 m out at 350 deg, and a guarded
    answer of 353 deg that cuts the fan short WHEN the vehicle avoids THEN it turns to the rock's
    point as seen from where it now is and pings only once aimed there; a return from that
    point inside the danger range sweeps. B2 blocks no sector on one echo, so flying 353 deg
    passed that rock inside the hull."""
    pilot = _pilot(MotionConfig(guard_period_s=0.0))
    _surveying(pilot)
    pilot.observe(Ping(0.2, 350.0, 5.1), _state(heading=350.0), TARGET)
    pilot.on_answer(353.0, "avoiding", _state(heading=350.0))
    assert pilot.mode == Mode.AVOID
    moved = _state(x=0.2, y=0.5, heading=353.0)
    command = pilot.command(moved, TARGET, 100.0)
    rock = (5.1 * math.sin(math.radians(350.0)), 5.1 * math.cos(math.radians(350.0)))
    to_rock = math.degrees(math.atan2(rock[0] - 0.2, rock[1] - 0.5)) % 360.0
    assert command.heading_deg == pytest.approx(to_rock) and not command.ping
    aimed = _state(x=0.2, y=0.5, heading=to_rock)
    assert pilot.command(aimed, TARGET, 100.0).ping
    pilot.observe(Ping(0.3, to_rock, math.dist(rock, (0.2, 0.5))), aimed, TARGET)
    assert pilot.mode == Mode.SWEEP


def test_a_refuted_echo_is_dropped_and_one_the_fan_confirmed_is_not_pinged_again() -> None:
    """GIVEN the same cut-short survey WHEN the ping at the rock's point returns nothing THEN
    the vehicle flies B2's heading again; and GIVEN a fan whose echo had a neighbour within
    ``confirm_radius_m`` WHEN a guarded answer cuts it short THEN it flies the answer at once."""
    pilot = _pilot(MotionConfig(guard_period_s=0.0))
    _surveying(pilot)
    pilot.observe(Ping(0.2, 350.0, 5.1), _state(heading=350.0), TARGET)
    pilot.on_answer(353.0, "avoiding", _state(heading=350.0))
    aim = pilot.command(_state(heading=350.0), TARGET, 100.0).heading_deg
    assert aim == pytest.approx(350.0)
    pilot.observe(Ping(0.3, 350.0, None), _state(heading=350.0), TARGET)
    command = pilot.command(_state(heading=350.0), TARGET, 100.0)
    assert pilot.mode == Mode.AVOID and command.heading_deg == 353.0 and command.ping

    pilot = _pilot(MotionConfig(guard_period_s=0.0))
    _surveying(pilot)
    pilot.observe(Ping(0.2, 349.0, 5.1), _state(heading=349.0), TARGET)
    pilot.observe(Ping(0.3, 350.0, 5.1), _state(heading=350.0), TARGET)
    pilot.on_answer(353.0, "avoiding", _state(heading=350.0))
    assert pilot.command(_state(heading=350.0), TARGET, 100.0).heading_deg == 353.0


def test_unseen_water_beside_b2s_heading_is_looked_at_then_the_heading_is_flown() -> None:
    """GIVEN an avoiding answer of 112 deg after a sweep WHEN the loop reports water no ping has
    crossed in the corridor along it, and widens the look to +-70 deg THEN the vehicle hovers and
    pings the fan from 42 to 182 deg before moving (a wall's end 59 deg off that heading, 2.2 m
    away, was passed 0.17 m off when flown blind); after the look it flies 112 deg again, and
    the same report within 1 m of the look starts no second one."""
    pilot = _pilot(MotionConfig(confirm_radius_m=0.0), SweepConfig(danger_half_width_deg=0.0))
    pilot.observe(Ping(0.0, 0.0, 4.0), _state(), TARGET)
    _complete_sweep(pilot)
    pilot.on_answer(112.0, "avoiding", _state())
    assert pilot.mode == Mode.AVOID
    pilot.unseen_ahead, pilot.look_half_width_deg = True, 70.0
    aims = []
    while pilot.mode == Mode.SURVEY or not aims:
        command = pilot.command(_state(heading=112.0), TARGET, 100.0)
        assert command.speed_mps == 0.0 and command.heading_deg is not None
        aims.append(round(command.heading_deg, 6))
        pilot.observe(Ping(0.0, command.heading_deg, None), _state(heading=112.0), TARGET)
        assert len(aims) < 200
    assert aims[0] == 42.0 and aims[-1] == 182.0 and len(aims) == 71
    assert pilot.mode == Mode.AVOID and pilot.desired_deg == 112.0
    command = pilot.command(_state(x=0.5, heading=112.0), TARGET, 100.0)
    assert pilot.mode == Mode.AVOID and command.heading_deg == 112.0 and command.speed_mps > 0.0


def test_a_moving_survey_looks_at_unseen_water_along_its_course_before_going_on() -> None:
    """GIVEN a survey moving on at survey speed (an echo 10 m ahead) WHEN the loop reports water
    no ping has crossed in the corridor along the course, 60 deg wide THEN it hovers and pings
    the fan from -60 to +60 deg round the course instead of going on with its +-14 deg fan (a
    corner 27 deg off a curving course was passed 0.18 m away); with nothing in it, it cruises."""
    pilot = _pilot(MotionConfig(confirm_radius_m=0.0), SweepConfig(danger_half_width_deg=0.0))
    pilot.observe(Ping(0.0, 0.0, 10.0), _state(), TARGET)
    assert pilot.mode == Mode.SURVEY
    assert pilot.command(_state(), TARGET, 100.0).speed_mps > 0.0
    pilot.unseen_ahead, pilot.look_half_width_deg = True, 60.0
    aims = []
    while pilot.mode == Mode.SURVEY:
        command = pilot.command(_state(), TARGET, 100.0)
        assert command.speed_mps == 0.0 and command.heading_deg is not None
        aims.append(round(command.heading_deg, 6))
        pilot.observe(Ping(0.0, command.heading_deg, None), _state(), TARGET)
        assert len(aims) < 200
    assert aims[0] == 300.0 and aims[-1] == 60.0 and len(aims) == 61
    assert pilot.mode == Mode.CRUISE


def test_a_moving_survey_whose_course_turns_away_hovers_through_the_rest_of_its_fan() -> None:
    """GIVEN a survey moving on at survey speed towards a target due north (its fan +-14 deg
    round north) WHEN the target becomes one due south-east (the waypoint was reached and the
    next lies 135 deg off) THEN the fan's bearings are pinged hovering, never moving along the
    old course; its fan ended with an echo, the next fan is centred on the new course, and moves
    again. (Going on along the old course took a vehicle 2.2 m towards a corner and 0.39 m
    from it.)"""
    pilot = _pilot(MotionConfig(confirm_radius_m=0.0), SweepConfig(danger_half_width_deg=0.0))
    pilot.observe(Ping(0.0, 0.0, 10.0), _state(), TARGET)
    assert pilot.mode == Mode.SURVEY
    first = pilot.command(_state(heading=346.0), TARGET, 100.0)
    assert first.heading_deg == pytest.approx(346.0) and first.speed_mps > 0.0
    south_east = (70.0, -70.0)
    aims: list[float] = []
    heading = 346.0
    while True:
        command = pilot.command(_state(heading=heading), south_east, 99.0)
        assert command.heading_deg is not None and pilot.mode == Mode.SURVEY
        heading = command.heading_deg
        if abs(signed_diff_deg(heading, 135.0)) <= 14.0:
            break
        assert command.speed_mps == 0.0, f"moved along {heading} deg"
        aims.append(heading)
        # An echo at 10 m on every bearing: the fan saw something, so a new fan follows.
        pilot.observe(Ping(0.0, heading, 10.0), _state(heading=heading), south_east)
        assert len(aims) < 100
    assert aims == pytest.approx([(346.0 + k) % 360.0 for k in range(29)])  # 346..14, hovering
    moving = pilot.command(_state(heading=121.0), south_east, 99.0)
    assert moving.heading_deg == pytest.approx(121.0) and moving.speed_mps > 0.0


def _sweep_after_moving(dx: float, dy: float, ping_deg: float = 0.0) -> list[float]:
    """The bearings of the danger sweep a pilot makes after its estimate moved from the origin
    to (dx, dy) in ten steps, each with a ping at ``ping_deg`` that met nothing."""
    pilot = _pilot(PAPER_MOTION, SweepConfig(look_half_width_deg=0.0, drift_look_m=1.0))
    here = _state()
    pilot.command(here, TARGET, 100.0)
    for k in range(1, 11):
        here = _state(dx * k / 10, dy * k / 10)
        pilot.command(here, TARGET, 100.0)
        pilot.observe(Ping(0.0, ping_deg, None), here, TARGET)
    pilot.observe(Ping(0.0, 0.0, 4.0), here, TARGET)
    assert pilot.mode == Mode.SWEEP
    aims = []
    while not pilot.decision_wanted:
        command = pilot.command(here, TARGET, 100.0)
        assert command.heading_deg is not None
        aimed = VehicleState(0.0, here.x_m, here.y_m, command.heading_deg, 0.0, 0.0)
        assert pilot.command(aimed, TARGET, 100.0).ping
        pilot.observe(Ping(0.0, command.heading_deg, 12.0), aimed, TARGET)
        aims.append(round(command.heading_deg, 6))
        assert len(aims) < 1000
    return aims


def test_a_sweep_after_a_drift_no_ping_looked_along_also_looks_the_way_it_went() -> None:
    """GIVEN a vehicle set 1.2 m east while its pings looked north, and ``drift_look_m`` 1 m
    WHEN a danger echo calls a sweep THEN after the fan of +-45 deg round north it pings +-45
    deg round east (the drift), 91 bearings more; set 0.8 m, or set north the way it pinged, or
    with pings 10 deg off the drift, the sweep is the fan round north alone."""
    north = [round((k - 45.0) % 360.0, 6) for k in range(91)]
    east = [round(45.0 + k, 6) for k in range(91)]
    assert _sweep_after_moving(1.2, 0.0) == north + east
    assert _sweep_after_moving(0.8, 0.0) == north
    assert _sweep_after_moving(0.0, 1.2) == north
    assert _sweep_after_moving(1.2, 0.0, ping_deg=80.0) == north  # 10 deg off the drift


def test_the_drift_look_is_off_by_default() -> None:
    """The same drift of 2 m east with the default config: the sweep is the fan round north."""
    pilot = _pilot(PAPER_MOTION, SweepConfig(look_half_width_deg=0.0))
    pilot.command(_state(), TARGET, 100.0)
    for k in range(1, 11):
        here = _state(0.2 * k, 0.0)
        pilot.command(here, TARGET, 100.0)
        pilot.observe(Ping(0.0, 0.0, None), here, TARGET)
    pilot.observe(Ping(0.0, 0.0, 4.0), here, TARGET)
    assert _complete_sweep(pilot) == 91
