"""Single-beam sensing: which bearings to ping, and what an echo means (paper section 2.3,
Figure 4, Algorithm 1). Pure: no clocks, no sockets.

The echo sounder is fixed to the body, so pinging a bearing means turning the vehicle to it. The
AUH can turn on the spot, so a sweep is a fan of bearings ``angle_step_deg`` apart that the
vehicle turns through, pinging once at each.

How we read Table 1's "detection number" (15): it is ``n`` of Algorithm 1, the number of
directions pinged on each side, counting the heading itself (lines 13 and 27 loop ``i = 2..n``
once to each side). With the 1 deg angle step this gives the paper's narrow fan of
2n - 1 = 29 directions over heading +-14 deg. The fan's half-width is ``(n - 1) * angle_step_deg``;
both numbers are configurable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controller_b1.geo import signed_diff_deg, wrap_deg
from protocol.tomlconf import field


@dataclass(frozen=True)
class SweepConfig:
    """Sensing parameters. Defaults from the paper's Table 1 unless said otherwise."""

    angle_step_deg: float = field(1.0, min=0.1, max=30.0)
    """Table 1 "angle step": the turn between two pings of a sweep."""
    detection_number: int = field(15, min=1, max=181)
    """Table 1 "detection number": directions per side of a sweep, the heading included."""
    detection_range_m: float = field(15.0, min=0.5, min_exclusive=True)
    """Table 1 "detection range": an echo nearer than this slows the vehicle and starts sweeping."""
    danger_range_m: float = field(5.0, min=0.1)
    """Table 1 "danger range": an echo nearer than this makes the vehicle hover, complete a sweep
    and ask B2 for a heading (VFH+)."""
    blocked_step_deg: float = field(5.0, min=0.5, max=45.0)
    """Our choice: when B2 answers "blocked" the vehicle sweeps the whole circle in these steps
    before asking again (72 pings), since the narrow fan saw too little to find a way out."""
    danger_half_width_deg: float = field(45.0, min=0.0, max=180.0)
    """Our change to the paper: the danger-range sweep around the travel heading spans this far
    either side (0: the paper's fan, ``half_width_deg``). VFH+ enlarges an obstacle cell at
    distance d by arcsin(r_rs / d), so a heading is only known to be safe once the beam has
    looked that far beside it: 45 deg covers every cell beyond r_rs / sin 45 = 4.2 m (r_rs = 3 m).
    With the paper's +-14 deg a sweep never looks at the corner of the obstacle being skirted,
    VFH+ reads the unseen corner as free water, and the vehicle clips it."""
    look_half_width_deg: float = field(40.0, min=0.0, max=90.0)
    """Our addition to the paper: before the vehicle sets off on a course it must first turn
    onto (more than ``motion.turn_in_place_deg`` from its heading: a lane end, a transit), it
    hovers and pings a fan this far either side of the new course, as a survey. The cruise
    weave only looks +-9 deg ahead, 0.7 m to the side at 4.5 m: a corner just beside the new
    course, inside the vehicle's 2 m corridor, is never in the beam otherwise. 40 deg takes in
    the near end of the corridor below (2 m aside at 3 m ahead is 34 deg off the course). 0: off
    (the paper's)."""
    look_step_deg: float = field(2.0, min=0.1, max=30.0)
    """The look fan's step: 41 pings for +-40 deg, 0.17 m apart at the 5 m danger range."""
    beam_step_fraction: float = field(0.5, min=0.0, max=1.0)
    """Our addition: every fan (sweeps, looks, surveys, the whole circle) is pinged at its own
    step or at this fraction of the sounder's full beam width, whichever is coarser (0: always
    its own step). A beam of width b answers for everything within b/2 of its axis (the nearest
    return in the cone), and B2 fuses each echo over that arc, so pings b/2 apart see every
    direction twice; 1 deg steps under a 10 deg beam ping each direction ten times and made a
    hovering sweep take 24 s. An exact ray (width 0, the paper's) keeps the Table 1 steps."""
    look_corridor_m: float = field(6.0, min=0.0, max=50.0)
    """Our addition: while cruising, the vehicle's corridor (its radius plus
    ``look_corridor_side_m`` either side of the course) from 3 m to this far ahead must have been
    crossed by the beam (B1's coverage map keeps every ping's ray); where a cell of it has not,
    the vehicle stops and looks along its course as above. On a curving course (a lane being
    rejoined, a transit) the +-9 deg weave can keep a corner 15-20 deg off the course until the
    vehicle passes it 0.2 m away. 6 m is the 5 m danger range and a metre to stop in; the look
    from 3 m spans +-34 deg of the corridor, inside the +-40 deg fan. 0: off (area missions
    only; a point-to-point leg has no coverage map)."""
    look_corridor_side_m: float = field(1.0, min=0.0, max=10.0)
    """How far beyond the vehicle's radius, either side, the corridor above reaches. 1 m: a corner
    1.6 m aside of a curving course, outside a corridor 0.5 m beyond the radius, was passed
    0.41 m away on a revisit transit (the corner was 20 deg off the course at 4.8 m)."""
    look_passed_echoes: bool = True
    """Our addition: a confirmed echo of B1's memory in that corridor (or in the one along B2's
    heading while avoiding) is looked at once since its last echo. The corridor is narrower
    than r_rs, and VFH+ never answers a heading past a cell its grid holds that close, so B2
    has lost it: its certainty there fell under the mask's level while B1's memory confirms
    it by its 3 x 3 block. The look's pings put it back into B2's grid. For an exact ray only
    (see ``ControlLoop``), and only while the corridor is narrower than r_rs (the radius plus
    ``look_corridor_side_m`` under r_r + d_s). False: only the echoes B2's window has dropped
    are looked at again."""
    drift_look_m: float = field(0.0, min=0.0, max=50.0)
    """Our addition, off by default (0): once B1's estimate has moved this far from where it was
    when a ping last looked the way it has moved (within ``half_width_deg``), the next
    danger-range sweep also pings a fan of ``danger_half_width_deg`` round that way. Under way
    the vehicle moves where it pings; hovering, a current the station keeping does not quite
    cancel sets it sideways, and the fans look where it wants to go. 1 m was flown on the
    realistic campaigns: better on ``traps``, but on ``mixed`` a flight it changed later met a
    corner that stale cells of the coverage map, placed from an estimate 12 m off since, called
    seen (README, "Look along the drift"). Still water never sets a hovering vehicle."""
    aim_tolerance_deg: float = field(0.5, min=0.01, max=10.0)
    """Our choice: the heading error below which the vehicle counts as pointing at a bearing."""
    lead_after_s: float = field(0.25, min=0.0, max=10.0)
    """Our choice: a hovering sweep commands its heading one more bearing ahead whenever a
    bearing took longer than this to reach (2.5 control steps; see ``Pilot._lead_bearing``)."""
    max_lead_steps: int = field(10, min=0, max=90)
    """The longest lead, in bearings: 10 at 1 deg turns a heading hold with a 1 s time constant
    at about 10 deg/s, one bearing per 0.1 s ping. 0: stop on every bearing."""
    aim_settle_s: float = field(0.5, min=0.0, max=10.0)
    """Our choice: a sweep bearing not aimed within this long is pinged anyway once the heading is
    within two angle steps of it, so a sweep never stalls on an autopilot that overshoots or
    jitters by more than the tolerance (each ping carries the bearing it was really taken at, and
    B2 fuses it there). Half a second is five control steps; an exact autopilot aims sooner."""

    def fan_step_deg(self, step_deg: float, beam_width_deg: float) -> float:
        """The step a fan of nominal step ``step_deg`` is pinged at under a beam of full width
        ``beam_width_deg`` (see ``beam_step_fraction``)."""
        return max(step_deg, self.beam_step_fraction * beam_width_deg)

    @property
    def half_width_deg(self) -> float:
        return (self.detection_number - 1) * self.angle_step_deg


LOOK_CORRIDOR_NEAR_M = 3.0
"""Where the corridor of ``SweepConfig.look_corridor_m`` begins ahead of the vehicle: its nearer
cells lie beside the vehicle, beyond the look fan (2 m aside at 2 m ahead is 45 deg off the
course), and were ahead of it, in the corridor, a few metres before."""


def corridor_far_m(leg_m: float, corridor_m: float) -> float:
    """How far ahead the look corridor (``SweepConfig.look_corridor_m``) reaches on a leg
    ``leg_m`` long: to the waypoint, at most ``corridor_m``. A leg shorter than the corridor's
    near end is checked to ``corridor_m`` as if it went on along its course: a revisit's
    waypoints can lie 1-3 m apart, and skipping every short leg took the vehicle up a chain of
    them to 0.77 m from a corner no ping had reached, none of its steps ever looked along."""
    if leg_m < LOOK_CORRIDOR_NEAR_M:
        return corridor_m
    return min(corridor_m, leg_m)


def fan(center_deg: float, half_width_deg: float, step_deg: float) -> tuple[float, ...]:
    """Bearings from ``center - half_width`` to ``center + half_width`` in ``step_deg`` steps,
    left (anticlockwise) to right, wrapped into [0, 360).

    A half-width of 180 deg or more gives the whole circle once, starting at the left end.
    """
    if step_deg <= 0.0:
        raise ValueError(f"step_deg: must be > 0, got {step_deg}")
    if half_width_deg >= 180.0:
        count = max(1, round(360.0 / step_deg))
        start = center_deg - 180.0
        return tuple(wrap_deg(start + i * 360.0 / count) for i in range(count))
    per_side = math.floor(half_width_deg / step_deg + 1e-9)
    return tuple(wrap_deg(center_deg + i * step_deg) for i in range(-per_side, per_side + 1))


def sweep_bearings(
    heading_deg: float,
    target_deg: float,
    config: SweepConfig,
    step_deg: float | None = None,
    echo_deg: float | None = None,
) -> tuple[float, ...]:
    """The danger-range sweep: the paper's fan around the heading, and, when the target lies
    outside it, a second fan around the bearing to the target, so VFH+ has ranges both where the
    vehicle points and where it wants to go. Ordered so the vehicle turns one way through each.
    ``step_deg``: the step pinged at (default ``angle_step_deg``; see ``beam_step_fraction``).

    ``echo_deg``: the bearing of the danger echo that called the sweep. Where it lies outside
    both fans (a look's wide fan met it), the sweep starts with the paper's fan around it, where
    the vehicle already points: one echo is below what VFH+ masks, and a sweep that never looks
    at the obstacle that called it leaves B2 answering "free" past an obstacle 1.7 m away."""
    width = config.half_width_deg
    step = config.angle_step_deg if step_deg is None else step_deg
    wide = max(width, config.danger_half_width_deg)
    first = fan(heading_deg, wide, step)
    to_target = abs(signed_diff_deg(target_deg, heading_deg)) > wide + step
    out = first + fan(target_deg, width, step) if to_target else first
    if echo_deg is None or abs(signed_diff_deg(echo_deg, heading_deg)) <= wide + step:
        return out
    if to_target and abs(signed_diff_deg(echo_deg, target_deg)) <= width + step:
        return out
    return fan(echo_deg, width, step) + out


def full_circle(
    heading_deg: float, config: SweepConfig, step_deg: float | None = None
) -> tuple[float, ...]:
    """The sweep after a "blocked" answer: the whole circle in ``blocked_step_deg`` steps (or
    ``step_deg``)."""
    return fan(heading_deg, 180.0, config.blocked_step_deg if step_deg is None else step_deg)


def classify(range_m: float | None, config: SweepConfig) -> str:
    """What one echo means: "danger" inside the danger range, "detected" inside the detection
    range, "clear" otherwise (including no echo)."""
    if range_m is None or range_m >= config.detection_range_m:
        return "clear"
    if range_m < config.danger_range_m:
        return "danger"
    return "detected"
