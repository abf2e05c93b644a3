"""avoider_b2.Avoider: whole decisions from sonar sweeps, as B1 would drive one session.

Obstacles exist only as geometry in the test's sonar (b2_world); B2 sees ranges, fuses them into
its grid and runs VFH+ stages 1-4 with the default config.
"""

from __future__ import annotations

import dataclasses
import math
import random
import struct

import numpy as np
import pytest
from b2_world import Circle, Obstacle, Segment, decide, hello, side, sweep

from avoider_b2 import Avoider
from avoider_b2.avoider import target_deg
from avoider_b2.vfh import wrap180
from protocol import Decide, Heading, Ranges, float32_array

SEED = 20240611


def _decide_once(
    obstacles: list[Obstacle],
    target_deg: float = 0.0,
    pose: tuple[float, float] = (0.0, 0.0),
    safety_m: float = 5.0,
    speed_mps: float = 0.0,
) -> tuple[Heading, Avoider]:
    """A fresh session, one 360-ping sweep at ``pose``, one DECIDE towards a target 60 m away
    along ``target_deg``."""
    avoider = Avoider.from_hello(hello(safety_m=safety_m))
    avoider.fuse(sweep(*pose, obstacles))
    tx = pose[0] + 60.0 * math.sin(math.radians(target_deg))
    ty = pose[1] + 60.0 * math.cos(math.radians(target_deg))
    return avoider.decide(decide(*pose, tx, ty, speed_mps=speed_mps)), avoider


def _blocked(bits: bytes | None) -> set[int]:
    assert bits is not None
    return set(np.flatnonzero(np.frombuffer(bits, np.uint8)).tolist())


def _free_run(masked: bytes | None, sector: int) -> list[int]:
    """The free sectors of the opening holding ``sector``, in clockwise order."""
    blocked = _blocked(masked)
    assert sector not in blocked
    first = sector
    while (first - 1) % 360 not in blocked and (first - 1) % 360 != sector:
        first -= 1
    run = []
    k = first
    while k % 360 not in blocked and len(run) < 360:
        run.append(k % 360)
        k += 1
    return run


def test_free_space_heads_for_the_target() -> None:
    """GIVEN open water (every beam: no echo)
    WHEN B2 decides towards a target at 37.5 deg
    THEN the heading is the target bearing itself, mode free, nothing blocked."""
    heading, _ = _decide_once([], target_deg=37.5)
    assert heading.mode == "free"
    assert heading.heading_deg == pytest.approx(37.5, abs=1e-9)
    assert _blocked(heading.masked) == set()


@pytest.mark.parametrize(
    ("wall", "expected_side"),
    [
        (Segment(-14.0, 10.0, 4.0, 10.0), "right"),  # shifted left: the right end is nearer
        (Segment(-4.0, 10.0, 14.0, 10.0), "left"),  # shifted right: the left end is nearer
    ],
)
def test_a_wall_across_the_path_is_passed_on_its_nearer_free_side(
    wall: Segment, expected_side: str
) -> None:
    """GIVEN a wall 10 m ahead across the path to a target due north, shifted to one side
    WHEN B2 decides (Table 1 vehicle: r_rs = 1 + 5 m)
    THEN the target is blocked and the heading turns towards the wall's nearer end."""
    heading, _ = _decide_once([wall])
    assert 0 in _blocked(heading.masked)
    assert heading.mode == "avoiding"
    assert heading.heading_deg is not None and side(heading.heading_deg) == expected_side


def test_an_obstacle_ahead_and_slightly_right_turns_the_vehicle_left() -> None:
    """GIVEN the paper's point-to-point case: heading 0 towards a target 60 m north, a round
    obstacle (r = 4 m) whose centre is 1.5 m right of the track; the vehicle approaches from
    30 m, pinging a 31-beam fan (+-15 deg) every metre (steps 5-13: seen, not yet in the danger
    range), then sweeps all round 5 m from the obstacle's face
    WHEN B2 decides there
    THEN it turns left: a heading in (180, 360), as the paper's 267.5 deg."""
    obstacle = [Circle(1.5, 30.0, 4.0)]
    avoider = Avoider.from_hello(hello())
    for y in np.arange(0.0, 21.0, 1.0):
        avoider.fuse(sweep(0.0, float(y), obstacle, bearings_deg=range(-15, 16)))
    avoider.fuse(sweep(0.0, 20.0, obstacle))
    heading = avoider.decide(decide(0.0, 20.0, 0.0, 80.0))
    assert heading.mode == "avoiding"
    assert heading.heading_deg is not None and 180.0 < heading.heading_deg < 360.0


def test_a_gap_narrower_than_the_enlarged_vehicle_is_blocked() -> None:
    """GIVEN r_rs = 1 + 0.5 m, so the vehicle needs a gap wider than 2 r_rs = 3 m, and two walls
    10 m ahead leaving a 2 m gap straight ahead
    WHEN B2 decides towards the gap
    THEN every sector through the gap is blocked and the heading lies outside the walls."""
    walls = [Segment(-15.0, 10.0, -1.0, 10.0), Segment(1.0, 10.0, 15.0, 10.0)]
    heading, _ = _decide_once(walls, safety_m=0.5)
    gap_deg = math.degrees(math.atan2(1.0, 10.0))
    assert _blocked(heading.masked) >= {k % 360 for k in range(-6, 7)}
    assert heading.heading_deg is not None and abs(wrap180(heading.heading_deg)) > 4 * gap_deg


def test_a_gap_wide_enough_is_taken_through_its_centre() -> None:
    """GIVEN the same walls leaving a 4 m gap (wider than 3 m), the target 3 deg off its centre
    WHEN B2 decides
    THEN the gap is a narrow opening (fewer than s_max = 16 free sectors) and the heading is its
    centre, straight through the middle (0 deg), not the target."""
    walls = [Segment(-15.0, 10.0, -2.0, 10.0), Segment(2.0, 10.0, 15.0, 10.0)]
    heading, _ = _decide_once(walls, target_deg=3.0, safety_m=0.5)
    run = _free_run(heading.masked, 0)
    assert 1 < len(run) < 16
    assert heading.mode == "avoiding"
    assert heading.heading_deg == 0.0
    assert heading.heading_deg == (run[0] + (len(run) - 1) / 2.0) % 360.0


def test_a_decide_that_lowers_the_safety_distance_is_flown_through_a_gap_the_session_blocks() -> (
    None
):
    """GIVEN r_rs = 1 + 2 m (2 r_rs = 6 m) and two walls 10 m ahead leaving a 5.8 m gap
    WHEN B2 decides towards the gap at the session's d_s THEN every sector through the gap is
    blocked; WHEN the DECIDE asks for d_s 1.25 m (v4; 2 (r_r + 1.25) = 4.5 m) THEN the heading
    goes through the gap, and the next DECIDE without it is blocked there again."""
    walls = [Segment(-15.0, 10.0, -2.5, 10.0), Segment(2.5, 10.0, 15.0, 10.0)]
    gap_deg = math.degrees(math.atan2(2.5, 10.0))
    avoider = Avoider.from_hello(hello(safety_m=2.0))
    avoider.fuse(sweep(0.0, 0.0, walls))
    session = avoider.decide(decide(0.0, 0.0, 0.0, 60.0))
    assert _blocked(session.masked) >= {k % 360 for k in range(-3, 4)}
    assert session.heading_deg is None or abs(wrap180(session.heading_deg)) > gap_deg
    lowered = avoider.decide(
        dataclasses.replace(decide(0.0, 0.0, 0.0, 60.0), safety_distance_m=1.25)
    )
    assert lowered.heading_deg is not None and abs(wrap180(lowered.heading_deg)) < gap_deg
    again = avoider.decide(decide(0.0, 0.0, 0.0, 60.0))
    assert again.heading_deg == session.heading_deg


def test_a_wide_opening_yields_its_borders_moved_s_max_over_2_inwards() -> None:
    """GIVEN one post 10 m ahead, so one wide opening runs round the back from its right edge
    to its left edge
    WHEN B2 decides towards the post
    THEN the two candidates are the opening's first free sector + 8 and its last - 8."""
    heading, avoider = _decide_once([Circle(0.0, 10.0, 1.0)])
    blocked = _blocked(heading.masked)
    assert 0 in blocked
    run = _free_run(heading.masked, 180)
    assert len(run) + len(blocked) == 360
    assert sorted(avoider.candidates_deg()) == sorted([(run[0] + 8) % 360, (run[-1] - 8) % 360])


def test_an_opening_across_north_is_one_opening_and_the_heading_lies_inside_it() -> None:
    """GIVEN posts 8 m east and 8 m west, leaving one opening from the north-west through north
    to the north-east, and the target at 10 deg
    WHEN B2 decides
    THEN the opening holding 0 also holds 359 (one run across 0/360) and the heading (the
    target) lies inside it."""
    heading, _ = _decide_once([Circle(8.0, 0.0, 1.0), Circle(-8.0, 0.0, 1.0)], 10.0, safety_m=1.0)
    run = _free_run(heading.masked, 0)
    assert 359 in run and 1 in run
    assert heading.mode == "free"
    assert heading.heading_deg == pytest.approx(10.0, abs=1e-9)
    assert round(heading.heading_deg) in run


def test_decisions_over_a_symmetric_obstacle_keep_to_one_side() -> None:
    """GIVEN a post straight ahead and a vehicle whose pose wobbles 0.3 m left and right as it
    creeps closer (12 decisions); fresh sessions flip between the two sides
    WHEN one session makes all 12 decisions (hysteresis and the previous-direction cost)
    THEN every heading is on the side of the first: no flip-flop."""
    post = [Circle(0.0, 9.0, 2.0)]
    poses = [(0.3 if i % 2 else -0.3, 0.25 * i) for i in range(12)]
    fresh = [_decide_once(post, pose=pose, safety_m=1.0)[0].heading_deg for pose in poses]
    assert {side(h) for h in fresh if h is not None} == {"left", "right"}
    avoider = Avoider.from_hello(hello(safety_m=1.0))
    sides = []
    for x, y in poses:
        avoider.fuse(sweep(x, y, post))
        heading = avoider.decide(decide(x, y, 0.0, 60.0))
        assert heading.heading_deg is not None
        sides.append(side(heading.heading_deg))
    assert set(sides) == {sides[0]}


def test_hovering_masks_nothing_but_moving_masks_the_close_side_back_to_the_rear() -> None:
    """GIVEN a post 3 m to the right and the target behind on the right (150 deg), free in H^B
    WHEN B2 decides hovering (speed 0: turning radius 0) and at 0.8 m/s (radius 0.8 / 30 deg/s
    = 1.53 m)
    THEN hovering it heads for the target (free); moving, the sectors from the post back to the
    rear are masked, the target among them, and it heads elsewhere."""
    post = [Circle(3.0, 0.0, 0.3)]
    hovering, _ = _decide_once(post, target_deg=150.0, safety_m=0.5)
    assert hovering.mode == "free" and hovering.heading_deg == pytest.approx(150.0, abs=1e-9)
    assert _blocked(hovering.masked) == _blocked(hovering.binary)
    moving, _ = _decide_once(post, target_deg=150.0, safety_m=0.5, speed_mps=0.8)
    assert 150 not in _blocked(moving.binary)
    assert set(range(130, 180)) <= _blocked(moving.masked)
    assert moving.mode == "avoiding" and moving.heading_deg is not None
    assert not 90.0 < moving.heading_deg < 180.0


def test_a_ring_of_returns_inside_r_rs_blocks_everything() -> None:
    """GIVEN posts every 20 deg on a 5 m ring round the vehicle, inside r_rs = 6 m
    WHEN B2 decides
    THEN every sector is blocked: mode blocked, no heading, no candidate."""
    ring = [
        Circle(5.0 * math.sin(math.radians(a)), 5.0 * math.cos(math.radians(a)), 0.6)
        for a in range(0, 360, 20)
    ]
    heading, avoider = _decide_once(ring)
    assert heading.mode == "blocked" and heading.heading_deg is None
    assert _blocked(heading.masked) == set(range(360))
    assert avoider.candidates_deg() == []


def test_shuffling_the_beams_changes_nothing() -> None:
    """GIVEN a sweep among a wall and a post, and the same pings in a shuffled order (seed 3)
    WHEN each feeds a fresh session that then decides
    THEN headings, modes and all three histograms are identical."""
    obstacles = [Segment(-6.0, 7.0, 9.0, 8.0), Circle(-3.0, 4.0, 1.0)]
    ranges = sweep(0.2, 0.1, obstacles)
    order = np.random.default_rng(3).permutation(360)
    shuffled = Ranges(
        ranges.seq,
        0,
        0.2,
        0.1,
        0.0,
        15.0,
        float32_array(np.frombuffer(ranges.bearings_deg, np.float32)[order].tolist()),
        float32_array(np.frombuffer(ranges.ranges_m, np.float32)[order].tolist()),
    )
    answers = []
    for message in (ranges, shuffled):
        avoider = Avoider.from_hello(hello())
        avoider.fuse(message)
        answers.append(avoider.decide(decide(0.2, 0.1, 0.2, 60.0)))
    first, second = answers
    assert first.heading_deg == second.heading_deg and first.mode == second.mode
    assert first.primary == second.primary
    assert (first.binary, first.masked) == (second.binary, second.masked)
    assert first.primary is not None and max(first.primary) > 0


def test_a_heading_answers_the_decide_and_carries_histograms_only_when_asked() -> None:
    """GIVEN a session with a post ahead
    WHEN B2 answers DECIDE seq 41 with histograms and seq 42 without
    THEN both answer their seq, the first carries 360 float32 densities and two 360-byte
    histograms, the second none, and compute_us is positive."""
    avoider = Avoider.from_hello(hello())
    avoider.fuse(sweep(0.0, 0.0, [Circle(0.0, 8.0, 1.0)]))
    full = avoider.decide(decide(0.0, 0.0, 0.0, 60.0, seq=41), seq=5, stamp_ns=9)
    bare = avoider.decide(decide(0.0, 0.0, 0.0, 60.0, seq=42, histograms=False))
    assert (full.answers, full.seq, full.stamp_ns, bare.answers) == (41, 5, 9, 42)
    assert full.primary is not None and len(full.primary) == 360
    assert full.binary is not None and full.masked is not None
    assert len(full.binary) == len(full.masked) == 360
    assert bare.primary is None and bare.binary is None and bare.masked is None
    assert full.compute_us > 0.0 and bare.compute_us > 0.0


def test_welcome_params_name_the_vfh_numbers_in_use() -> None:
    """GIVEN B1's HELLO for the Table 1 vehicle (r_r 1 m, d_s 5 m, 360 sectors, 30 deg/s)
    WHEN the session reports its parameters
    THEN they state r_rs = 6 m, alpha = 1 deg, the window, the thresholds and the weights."""
    params = Avoider.from_hello(hello()).welcome_params()
    assert params["r_rs_m"] == 6.0 and params["sectors"] == 360.0 and params["alpha_deg"] == 1.0
    assert params["cell_m"] == 0.5 and params["window_cells"] == 61.0
    assert params["window_radius_m"] == 15.0
    assert (params["tau_low"], params["tau_high"]) == (100.0, 200.0)
    assert (params["mu1"], params["mu2"], params["mu3"], params["s_max"]) == (5.0, 2.0, 2.0, 16.0)
    assert params["max_yaw_rate_dps"] == 30.0 and params["sonar_max_range_m"] == 15.0
    assert all(isinstance(v, float) and math.isfinite(v) for v in params.values())


def _pings(avoider: Avoider, range_m: float, times: int) -> None:
    for seq in range(times):
        avoider.fuse(
            Ranges(seq, 0, 0.0, 0.0, 0.0, 15.0, float32_array([0.0]), float32_array([range_m]))
        )


def test_one_stray_echo_blocks_nothing_but_two_pings_in_the_danger_range_do() -> None:
    """GIVEN the default grid and thresholds (increment 3, a = 10, tau 100/200)
    WHEN one echo comes back from the window's edge (14.8 m), one from 3 m, and two pings
    confirm a cell 4.5 m ahead, inside the 5 m danger range
    THEN the single echoes block no sector (m = 11 and 82 < tau_low) and the confirmed cell
    blocks the sectors round north (m = 36 (10 - 0.01 * 9.5^2) > tau_high)."""
    for range_m in (14.8, 3.0):
        avoider = Avoider.from_hello(hello())
        _pings(avoider, range_m, 1)
        heading = avoider.decide(decide(0.0, 0.0, 0.0, 60.0))
        assert heading.primary is not None and 0.0 < max(heading.primary) < 100.0
        assert _blocked(heading.binary) == set() and heading.mode == "free"
    avoider = Avoider.from_hello(hello())
    _pings(avoider, 4.5, 2)
    heading = avoider.decide(decide(0.0, 0.0, 0.0, 60.0))
    assert heading.primary is not None and max(heading.primary) > 200.0
    assert {0, 1, 359} <= _blocked(heading.binary)
    assert heading.mode == "avoiding"


def _former_target_deg(d: Decide) -> float:
    """B2's own bearing formula before it took controller_b1.geo's: the reference below."""
    dx, dy = d.target_x_m - d.x_m, d.target_y_m - d.y_m
    if dx == 0.0 and dy == 0.0:
        return d.heading_deg
    bearing = math.atan2(dx, dy) * (180.0 / math.pi) % 360.0
    bearing = 0.0 if bearing >= 360.0 else bearing
    return d.heading_deg if math.isnan(bearing) else bearing


def _coordinate(rng: random.Random) -> float:
    """Coordinates as they come: survey metres, tiny offsets, signed zeros, exact repeats."""
    kind = rng.randrange(5)
    if kind == 0:
        return rng.uniform(-5000.0, 5000.0)
    if kind == 1:
        return rng.uniform(-1e-9, 1e-9)
    if kind == 2:
        return rng.choice((0.0, -0.0))
    if kind == 3:
        return float(rng.randrange(-50, 51))
    return rng.choice((1e-300, -1e-300, 5e-324, 1e300))


def test_the_target_direction_is_the_former_formula_bit_for_bit() -> None:
    """GIVEN 50000 seeded DECIDE poses and targets (far, tiny, signed-zero, on the axes,
    coincident, subnormal) and a few non-finite ones
    WHEN stage 4's target direction comes from controller_b1.geo.bearing_deg
    THEN every one has the very bits of B2's former atan2(dx, dy) % 360 formula, +0.0 for due
    north from x = +0.0 to x = -0.0 included, and the heading where the points coincide."""
    rng = random.Random(SEED)
    cases = [
        Decide(0, 0, 0.0, 0.0, 12.5, -0.0, 5.0, 0.0),
        Decide(0, 0, 3.0, 4.0, 12.5, 3.0, 4.0, 0.0),
        Decide(0, 0, math.nan, 0.0, 12.5, 1.0, 1.0, 0.0),
        Decide(0, 0, math.inf, 0.0, 12.5, math.inf, 1.0, 0.0),
        Decide(0, 0, 0.0, -math.inf, 12.5, 1.0, 1.0, 0.0),
    ]
    for _ in range(50000):
        x, y = _coordinate(rng), _coordinate(rng)
        tx = x if rng.random() < 0.1 else _coordinate(rng)
        ty = y if rng.random() < 0.1 else _coordinate(rng)
        cases.append(Decide(0, 0, x, y, rng.uniform(0.0, 360.0), tx, ty, 0.0))
    for case in cases:
        got, want = target_deg(case), _former_target_deg(case)
        where = f"{case} (seed {SEED})"
        assert struct.pack("<d", got) == struct.pack("<d", want), where
        assert 0.0 <= got < 360.0, where
    assert struct.pack("<d", target_deg(cases[0])) == struct.pack("<d", 0.0)
    assert target_deg(cases[1]) == 12.5


def _towards(target_y_m: float, rock: Circle) -> Heading:
    """One sweep at the origin with ``rock`` ahead, then a DECIDE towards (0, target_y_m)."""
    avoider = Avoider.from_hello(hello(safety_m=2.0))  # r_rs = 3 m
    avoider.fuse(sweep(0.0, 0.0, [rock]))
    return avoider.decide(decide(0.0, 0.0, 0.0, target_y_m))


def test_a_target_short_of_an_obstacle_is_flown_to_when_the_line_to_it_is_r_rs_clear() -> None:
    """GIVEN a rock whose face is 7.8 m due north and a target 3 m north (4.8 m short of the
    face, more than r_rs = 3 m) WHEN deciding THEN the answer is the target itself (mode free),
    although the masked histogram blocks its direction: VFH+ blocks a direction for an
    enlarged cell however far beyond the target it lies."""
    reply = _towards(3.0, Circle(0.0, 9.8, 2.0))
    assert (reply.mode, reply.heading_deg) == ("free", 0.0)
    assert reply.masked is not None and reply.masked[0] == 1


def test_a_target_within_r_rs_of_an_obstacle_is_not_flown_to() -> None:
    """GIVEN the same rock and a target 1.8 m short of its face THEN VFH+'s own answer stands:
    a heading off to one side, not the target."""
    reply = _towards(6.0, Circle(0.0, 9.8, 2.0))
    assert reply.mode == "avoiding" and reply.heading_deg is not None
    assert abs(wrap180(reply.heading_deg)) >= 15.0


def test_a_line_that_grazes_an_obstacle_beside_it_is_not_flown() -> None:
    """GIVEN a rock 2.5 m beside the middle of the line to a target 8 m north THEN the target's
    direction stays refused: every cell within r_rs of the line counts, not only those beyond."""
    reply = _towards(8.0, Circle(3.5, 4.0, 1.0))
    assert reply.heading_deg is not None
    assert abs(wrap180(reply.heading_deg)) >= 5.0
