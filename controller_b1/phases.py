"""The mission's phases after the lanes: revisits of what the lanes missed. Pure: time, poses
and pings are arguments.

B1 owns the mission, revisits included (BA*'s and C*'s idea: a boustrophedon plan, then its
holes found and covered). :class:`Revisits` keeps B1's coverage map
(:mod:`controller_b1.covermap`) on the navigation estimate, from the track and every ping, and
when a phase's waypoints are done plans the next one with :func:`controller_b1.revisit.
plan_revisits`: short boustrophedon passes over each uncovered region larger than
``revisit.min_region_m2``, reached over known-free space. The avoidance loop still guards every
metre: a revisit phase is an ordinary :class:`~controller_b1.mission.Mission` flown by the same
pilot. What the plan cannot reach is reported in ``mission.json`` with its reason.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

from controller_b1 import coverage
from controller_b1.config import B1Config
from controller_b1.coverage.frame import default_lane_heading_deg
from controller_b1.coverage.lanes import lane_spacing_m
from controller_b1.covermap import CoverMap
from controller_b1.deadend import find_escape
from controller_b1.detour import Detour
from controller_b1.drivers import MissionSpec, Ping
from controller_b1.geo import bearing_deg, bearing_vector
from controller_b1.mission import Mission
from controller_b1.revisit import NARROW, Geometry, RevisitPlan, cover_map, plan_revisits

log = logging.getLogger("auh-b1")


class EscapeStep(NamedTuple):
    """B1's own step on an escape where B2 answers "blocked" (:meth:`Phases.escape_heading`)."""

    heading_deg: float
    reach_m: float
    """Only an echo nearer than this, ahead, is danger to the step: the step's end keeps
    ``reach_m`` less its length from every confirmed echo cell's centre."""
    length_m: float
    """How far the step goes: as far as it was checked."""


ESCAPE_STEP_M = 0.5
"""B1's own escape step (:meth:`Phases.escape_heading`): how far it goes, as far as it is
checked, and its margin over r_r."""

ESCAPE_REPLANS = 3
"""How often one escape is planned again when its way turns out to cross an obstacle
(:meth:`Phases.note_answer`) before it is given up and the interrupted mission resumes."""


def plan_waypoints(spec: MissionSpec, config: B1Config) -> tuple[coverage.Waypoint, ...]:
    """The waypoints of the mission: boustrophedon lanes over the area, or a straight leg."""
    start = (spec.start_x_m, spec.start_y_m)
    if spec.target is not None:
        return coverage.straight_leg(start, spec.target, config.mission.transit_spacing_m)
    plan = coverage.plan_coverage(
        spec.area_points,
        swath_m=spec.swath_m,
        overlap=spec.overlap,
        start=start,
        lane_heading_deg=spec.lane_heading_deg,
    )
    return plan.waypoints


class Revisits:
    """The coverage map of one area mission and the revisit phases planned from it (at most
    ``revisit.max_rounds``: each round flies what the last left, and what is left after the last
    round is reported)."""

    def __init__(
        self, spec: MissionSpec, config: B1Config, radius_m: float, beam_width_deg: float = 0.0
    ) -> None:
        self.config = config
        self.spec = spec
        # A cone's first return at r leaves the whole cone clear up to r: its axis and the
        # axes halfway to its edges are marked, so fans pinged half a beam apart
        # (``SweepConfig.beam_step_fraction``) leave no cell between their rays uncrossed.
        quarter = 0.25 * beam_width_deg
        self._side_rays_deg = (-quarter, quarter) if quarter > 0.0 else ()
        # The cone's first return also shows where its earlier echoes were not: with
        # revisit.cone_clearing, the map's echo positions near its axis and short of the return
        # are forgotten (CoverMap.clear_points). An exact ray does not: grazing a face, it
        # passes the face's own echoes.
        self._clear_tan = math.tan(math.radians(quarter)) if config.revisit.cone_clearing else 0.0
        self.swath_m = spec.swath_m
        heading = spec.lane_heading_deg
        if heading is None:
            heading = default_lane_heading_deg(spec.area_points)
        self.geometry = Geometry(
            radius_m=radius_m,
            safety_m=config.vehicle.safety_distance_m,
            swath_m=spec.swath_m,
            lane_spacing_m=lane_spacing_m(spec.swath_m, spec.overlap),
            lane_heading_deg=heading,
            centre_routes=beam_width_deg <= 0.0,
        )
        # For an exact ray, the map confirms an echo by the echo memory's own rule, as the
        # corridor checks do (ControlLoop._echo_confirmed); under a cone by a cell's own hits,
        # where single echoes are mostly spurious returns and arcs placed beside a face.
        self.map: CoverMap = cover_map(
            spec.area_points,
            config.revisit,
            fence_margin_m=config.mission.fence_margin_m,
            confirm_blocks=self.geometry.centre_routes,
        )
        self.detour = (
            Detour(
                self.map,
                radius_m + config.vehicle.safety_distance_m + config.revisit.route_margin_m,
                config.revisit.echo_min_hits,
                config.detour,
                fence_inset_m=config.revisit.route_margin_m,
                centres=self.geometry.centre_routes,
            )
            if config.detour.enabled
            else None
        )
        """Planned detours over the same map (:mod:`controller_b1.detour`)."""
        self.rounds = 0
        self.plans: list[RevisitPlan] = []
        self.started_s: list[float] = []
        """When each round that had waypoints set off (backend seconds)."""
        self.escapes = 0
        self.replans = 0
        self.round_replans = 0
        """Rounds planned again (:meth:`replan`), all rounds together; ``replans`` counts the
        escapes planned again."""
        self._this_round_replans = 0

    @classmethod
    def for_mission(
        cls, spec: MissionSpec, config: B1Config, radius_m: float, beam_width_deg: float = 0.0
    ) -> Revisits | None:
        """Revisits for an area mission with revisits enabled; None for a point-to-point leg."""
        if spec.target is not None or len(spec.area_points) < 3 or not config.revisit.enabled:
            return None
        return cls(spec, config, radius_m, beam_width_deg)

    def track(self, x_m: float, y_m: float) -> None:
        """Every control step: the swath covers the map along the track."""
        self.map.mark_track(x_m, y_m, self.swath_m)

    def ping(
        self, x_m: float, y_m: float, ping: Ping, max_range_m: float, refute_m: float = 0.0
    ) -> None:
        """Every ping: the cells the beam crossed are known free, and the echoes it crossed
        within ``refute_m`` (:func:`controller_b1.echoes.refute_reach_m`) lose one. Its own echo
        comes to :meth:`echo` once placed."""
        ux, uy = bearing_vector(ping.bearing_deg)
        reach = max_range_m if ping.range_m is None else ping.range_m
        end_x, end_y = x_m + reach * ux, y_m + reach * uy
        crossed = self.map.mark_free_ray(x_m, y_m, end_x, end_y)
        for offset in self._side_rays_deg:
            vx, vy = bearing_vector(ping.bearing_deg + offset)
            self.map.mark_free_ray(x_m, y_m, x_m + reach * vx, y_m + reach * vy)
        if ping.range_m is None:
            return
        refuted = self.map.refute_ray(x_m, y_m, ux, uy, refute_m)
        if self._clear_tan > 0.0:
            clear_to = ping.range_m - self.config.revisit.clear_margin_m
            changed = self.map.clear_points(x_m, y_m, ux, uy, clear_to, self._clear_tan, crossed)
            refuted.extend(index for index, _ in changed)
        if self.detour is not None and refuted:
            self.detour.on_refuted(refuted)

    def echo(self, x_m: float, y_m: float) -> None:
        """An echo, placed where in its beam it most likely came from
        (:mod:`controller_b1.arcecho`), is an obstacle."""
        self.map.mark_echo(x_m, y_m)
        if self.detour is not None:
            self.detour.on_echo(x_m, y_m)

    def next_phase(self, done: Mission, x_m: float, y_m: float, t_s: float) -> Mission | None:
        """When ``done``'s waypoints are all reached or attempted: the revisit phase to fly next
        (its echo memory carried over), or None when nothing worth a revisit is left or the
        rounds are used up."""
        if self.rounds >= self.config.revisit.max_rounds:
            return None
        self.rounds += 1
        self._this_round_replans = 0
        plan = self._plan(x_m, y_m, t_s, f"revisit round {self.rounds}")
        self.plans.append(plan)
        phase = self._phase_of(plan, done, x_m, y_m, t_s)
        if phase is not None:
            self.started_s.append(t_s)
        return phase

    def replan(self, round_: Mission, x_m: float, y_m: float, t_s: float) -> Mission | None:
        """The round under way gave a waypoint up (inside or against an obstacle, in a pocket
        echoes close off, or its leg out of time): the rest of the round planned again from the
        map as it is now, at most ``revisit.max_replans`` times a round (counted in
        ``round_replans``). None when the budget is spent or the new plan is empty (the vehicle
        may stand within r_rs of the obstacle it found, off every safe cell): the round then
        flies on as planned.

        A plan treats water no ping has crossed as free, so it can lay passes and transits
        through the inside of an obstacle whose far faces were never seen. Once the vehicle
        finds one, the rest of the plan still runs through it: on realistic ``mixed`` 3, 22 of
        a round's 24 waypoints given up lay within r_rs of an obstacle, and the vehicle spent
        the round's hours on the transits between them."""
        if self._this_round_replans >= self.config.revisit.max_replans:
            return None
        self._this_round_replans += 1
        label = f"revisit round {self.rounds} planned again ({self._this_round_replans})"
        plan = self._plan(x_m, y_m, t_s, label)
        if not plan.waypoints:
            return None
        # A plan from where a waypoint was given up (often beside the obstacle it found) can
        # call a region narrow that the old plan, flown on, reaches under VFH+: its throats a
        # little over 2 r_rs wide, closed on the map by the echoes met since (ideal ``corners``
        # 33 fell 0.993 -> 0.906, realistic ``corners`` 20 0.912 -> 0.705). So the new plan is
        # flown only if it leaves no more water narrow than the old one did.
        if _narrow_m2(plan) > _narrow_m2(self.plans[-1]) + self.config.revisit.min_region_m2:
            log.info("%s: leaves more water narrow than the plan flown, which flies on", label)
            return None
        self.round_replans += 1
        self.plans.append(plan)
        return self._phase_of(plan, round_, x_m, y_m, t_s)

    def _plan(self, x_m: float, y_m: float, t_s: float, label: str) -> RevisitPlan:
        """The revisits planned on the map from the pose, logged under ``label``."""
        plan = plan_revisits(self.map, (x_m, y_m), self.geometry, self.config.revisit)
        log.info(
            "%s at t_s=%.1f: %d regions, %d waypoints, %.0f m of passes, %.0f m of transit, "
            "%d unreachable",
            label,
            t_s,
            len(plan.regions),
            len(plan.waypoints),
            plan.passes_m,
            plan.transit_m,
            len(plan.unreachable),
        )
        if log.isEnabledFor(logging.DEBUG):
            log.debug(
                "%s waypoints: %s",
                label,
                " ".join(f"{w.kind}({w.x_m:.2f},{w.y_m:.2f})" for w in plan.waypoints),
            )
        return plan

    def _phase_of(
        self, plan: RevisitPlan, after: Mission, x_m: float, y_m: float, t_s: float
    ) -> Mission | None:
        """The phase that flies ``plan`` with ``after``'s echo memory; None if it is empty."""
        if not plan.waypoints:
            return None
        waypoints = tuple((w.x_m, w.y_m) for w in plan.waypoints)
        passes = tuple(w.kind == coverage.TRANSIT for w in plan.waypoints)
        clearance = after.clearance_m
        passage = self.passage_safety_m
        if passage is not None:
            clearance = min(clearance, self.geometry.radius_m + passage)
        return self._phase(after, waypoints, passes, clearance, x_m, y_m, t_s)

    @property
    def passage_safety_m(self) -> float | None:
        """d_s on a leg that threads a passage (``revisit.passage_safety_m``), or None when it
        is off (0, or no lower than the session's d_s) or the sounder has a beam width: under a
        cone B1's map holds a face where in the beam its echo most likely came from, on an
        estimate that drifts, so a leg it finds clear by r_r plus that d_s is not one that
        keeps it from the truth (realistic ``mixed`` 2 passed a face at 0.28 m)."""
        passage = self.config.revisit.passage_safety_m
        if not self.geometry.centre_routes or passage <= 0.0 or passage >= self.geometry.safety_m:
            return None
        return passage

    def escape(
        self, stuck: Mission, x_m: float, y_m: float, t_s: float, replan: bool = False
    ) -> Mission | None:
        """A dead end (the pilot found no way twice running): the way out of a pocket whose
        exits are all narrower than 2 r_rs, towards ``stuck``'s next waypoints, as a short
        transit phase (None when the vehicle is not trapped or there is no way out).
        ``replan``: the way of the escape under way crossed an obstacle, and this plans it
        again (counted in ``replans``, not ``escapes``)."""
        if stuck.done:
            return None
        # First where the stuck leg goes on past the obstacle (its guidance target on the leg,
        # which rejoin moves beyond confirmed echoes), then its next waypoints: the way out
        # rejoins the leg it left, never a far waypoint across unswept lanes.
        goals = (
            stuck.guidance_target(x_m, y_m, steer=False),
            *stuck.waypoints[stuck.progress.index : stuck.progress.index + 3],
        )
        found = find_escape(self.map, (x_m, y_m), self.geometry, goals, self.config.revisit)
        # A way out of a wide pocket is taken too: a vehicle that VFH+ has let inside r_rs of
        # obstacles on two sides gets "blocked" in every direction, trapped or not.
        if found is None or not found.waypoints:
            return None
        if replan:
            self.replans += 1
        else:
            self.escapes += 1
        log.info(
            "%s: escaping over %d waypoints, %.0f m (%.0f m backing out)",
            f"escape replanned at t_s={t_s:.1f}, its way crossed an obstacle"
            if replan
            else "dead end",
            len(found.waypoints),
            found.length_m,
            found.backing_m,
        )
        log.info(
            "escape waypoints: %s", " ".join(f"({w.x_m:.2f},{w.y_m:.2f})" for w in found.waypoints)
        )
        waypoints = tuple((w.x_m, w.y_m) for w in found.waypoints)
        # The way out runs closer than r_rs by design (r_r + d_s / 2 while backing out): its
        # waypoints are unreachable only against the hull itself.
        passes = (True,) * (len(waypoints) - 1) + (False,)
        return self._phase(stuck, waypoints, passes, self.geometry.radius_m, x_m, y_m, t_s)

    def _phase(
        self,
        after: Mission,
        waypoints: tuple[tuple[float, float], ...],
        pass_through: tuple[bool, ...],
        clearance_m: float,
        x_m: float,
        y_m: float,
        t_s: float,
    ) -> Mission:
        """A phase from the pose on, flown with ``after``'s echo memory."""
        phase = Mission(
            waypoints,
            (x_m, y_m),
            self.config.motion.cruise_speed_mps,
            self.config.mission,
            t_s,
            clearance_m=clearance_m,
            pass_through=pass_through,
        )
        phase.echoes = after.echoes
        return phase

    def summary(self, phases: list[Mission]) -> dict[str, Any]:
        """``mission.json``'s ``revisits``: the rounds flown, their waypoints' outcomes, and
        what the last plan could not reach, with reasons and areas."""
        last = self.plans[-1] if self.plans else None
        unreachable = (
            []
            if last is None
            else [
                {
                    "reason": item.reason,
                    "area_m2": round(item.region.area_m2, 1),
                    "free_m2": round(item.region.free_m2, 1),
                    "point": [round(c, 2) for c in item.region.point],
                }
                for item in last.unreachable
            ]
        )
        return {
            "rounds": self.rounds,
            "started_s": [round(t, 2) for t in self.started_s],
            "escapes": self.escapes,
            "escape_replans": self.replans,
            "round_replans": self.round_replans,
            "waypoints": sum(len(p.waypoints) for p in self.plans),
            "reached": sum(len(m.progress.reached) for m in phases),
            "attempted": sum(len(m.progress.attempted) for m in phases),
            "passes_m": round(sum(p.passes_m for p in self.plans), 1),
            "transit_m": round(sum(p.transit_m for p in self.plans), 1),
            "map_covered_fraction": round(self.map.covered_fraction(), 4),
            "unreachable": unreachable,
        }


def _narrow_m2(plan: RevisitPlan) -> float:
    """What a plan leaves unreached behind passages narrower than 2 r_rs on the map, m^2: the
    water VFH+ may still fly into, unlike a region with no way in at all inside the fence."""
    return sum(u.region.area_m2 for u in plan.unreachable if u.reason == NARROW)


class Phases:
    """Which mission is flown now: the lanes (``main``), then revisit rounds, with an escape
    from a dead end flown before the mission it interrupted resumes. The loop asks
    :attr:`active` every step and calls :meth:`on_done` and :meth:`note_answer`."""

    def __init__(self, main: Mission, revisits: Revisits | None) -> None:
        self.main = main
        self.active = main
        self.revisits = revisits
        self.rounds: list[Mission] = []
        self._suspended: tuple[Mission, float] | None = None
        self._blocked_runs = 0
        self._escaped: set[tuple[int, int]] = set()
        self._replans = 0
        self._foreseen: frozenset[int] = frozenset()

    def on_done(self, x_m: float, y_m: float, t_s: float) -> bool:
        """The active mission is done: resume the one an escape interrupted, or start the next
        revisit round. Returns whether there is more to fly."""
        if self._suspended is not None:
            resumed, since_s = self._suspended
            self._suspended = None
            resumed.pause(t_s - since_s)  # the escape's time is not the leg's own
            self.active = resumed
            if not resumed.done:
                return True
        if self.revisits is None:
            return False
        phase = self.revisits.next_phase(self.active, x_m, y_m, t_s)
        if phase is None:
            return False
        self._fly_round(phase)
        return True

    def on_given_up(
        self,
        x_m: float,
        y_m: float,
        t_s: float,
        indices: Sequence[int],
        stalled_at: tuple[float, float] | None = None,
    ) -> bool:
        """The active mission gave the waypoints ``indices`` up this step (``stalled_at``: where
        the last one's leg was to end, if it ran out of time; None: all were given up for an
        obstacle). In a revisit round with waypoints left, the stall is kept out of later plans
        (:meth:`CoverMap.mark_stall`) and the rest of the round is planned again
        (:meth:`Revisits.replan`) and flown instead. Not for waypoints that already lay within
        r_rs of a confirmed echo in the round's echo memory when the round was planned: the
        plan (on the coverage map, which confirms an echo by its own rule) is then no worse
        for them, and planning again from the same map would give them up again at once.
        Returns whether the active mission changed."""
        active = self.active
        if (
            self.revisits is None
            or self.escaping
            or not self.rounds
            or active is not self.rounds[-1]
        ):
            return False
        if stalled_at is not None:
            self.revisits.map.mark_stall(*stalled_at)
        elif all(i in self._foreseen for i in indices):
            return False
        if active.done:
            return False
        phase = self.revisits.replan(active, x_m, y_m, t_s)
        if phase is None:
            return False
        self._fly_round(phase)
        return True

    def _fly_round(self, phase: Mission) -> None:
        """Make a revisit round's phase the active mission, noting which of its waypoints its
        echo memory already puts within r_rs of an obstacle (:meth:`on_given_up`)."""
        self.active = phase
        self.rounds.append(phase)
        echoes = phase.echoes
        self._foreseen = frozenset(
            i
            for i, (x, y) in enumerate(phase.waypoints)
            if echoes.confirmed_within(x, y, phase.clearance_m)
        )

    def note_answer(self, blocked: bool, x_m: float, y_m: float, t_s: float) -> None:
        """After each answer of B2's: a second "blocked" in a row is a dead end, and the way out
        (:meth:`Revisits.escape`) is flown first when there is one. While one is flown, a way
        that crosses an obstacle is planned again (:meth:`_replan_escape`)."""
        if self.escaping and self._escape_crosses_obstacle(x_m, y_m):
            self._replan_escape(x_m, y_m, t_s)
            return
        if not blocked:
            self._blocked_runs = 0
            return
        self._blocked_runs += 1
        if self._blocked_runs < 2 or self.revisits is None or self._suspended is not None:
            return
        self._blocked_runs = 0
        stuck = self.active
        key = (id(stuck), stuck.progress.index)
        if key in self._escaped:
            # The way out was flown from this waypoint already and led back here: the waypoint
            # is attempted (skipped) instead, so a dead end never loops.
            stuck.attempt_current(t_s, x_m, y_m)
            log.info("dead end again before waypoint %d: attempted", key[1])
            return
        escape = self.revisits.escape(stuck, x_m, y_m, t_s)
        if escape is not None:
            self._escaped.add(key)
            self._suspended = (stuck, t_s)
            self.active = escape
            self._replans = 0

    def _escape_crosses_obstacle(self, x_m: float, y_m: float) -> bool:
        """Whether the straight way from the pose to the escape's current waypoint crosses a
        confirmed echo (within half the hull's radius of it: a face across the way, not a
        wall the backing out passes at r_r by design).

        An escape is planned over unknown water as if it were free, as revisits are. Once
        the sonar finds a wall across it, flying on is a livelock: B2 answers "blocked", B1
        steps towards the waypoint behind the wall, the ping ahead is in danger range and the
        vehicle sweeps again, for as long as the leg's budget lasts. Hovering through it, a
        vehicle whose station keeping restarts with each step was set 4.7 m sideways in 180 s
        onto a C's arm that no fan towards the waypoint looked at."""
        current = self.active.current
        if current is None or self.revisits is None:
            return False
        radius = 0.5 * self.revisits.geometry.radius_m
        echoes = self.active.echoes
        length = math.dist((x_m, y_m), current)
        steps = max(1, math.ceil(length / radius))
        for k in range(steps + 1):
            f = k / steps
            if echoes.confirmed_within(
                x_m + f * (current[0] - x_m), y_m + f * (current[1] - y_m), radius
            ):
                return True
        return False

    def _replan_escape(self, x_m: float, y_m: float, t_s: float) -> None:
        """The escape's way crosses an obstacle: plan it again on what the map knows now, at
        most :data:`ESCAPE_REPLANS` times; then (or when there is no way) give it up, and the
        interrupted mission resumes under its own rules (a second dead end before the same
        waypoint attempts it)."""
        assert self._suspended is not None and self.revisits is not None
        stuck, since_s = self._suspended
        escape = None
        if self._replans < ESCAPE_REPLANS:
            self._replans += 1
            escape = self.revisits.escape(stuck, x_m, y_m, t_s, replan=True)
        if escape is not None:
            self.active = escape
            return
        log.info("escape given up at t_s=%.1f: its way crosses an obstacle", t_s)
        self._suspended = None
        stuck.pause(t_s - since_s)
        self.active = stuck

    def leg_safety_m(self, x_m: float, y_m: float) -> float | None:
        """The safety distance for a DECIDE from (x, y) on the active mission's current leg:
        ``revisit.passage_safety_m`` on a revisit round's leg that threads a passage (the line
        to its waypoint keeps r_r plus that from every confirmed echo but not r_rs), else None
        (the session's d_s). Lanes and escapes always keep the session's."""
        revisits = self.revisits
        # An escape or the lanes are never the last round.
        if revisits is None or not self.rounds or self.active is not self.rounds[-1]:
            return None
        passage = revisits.passage_safety_m
        current = self.active.current
        if passage is None or current is None:
            return None
        geometry = revisits.geometry
        nearest = self.active.echoes.nearest_confirmed_to_segment_m(
            (x_m, y_m), current, geometry.clearance_m
        )
        if geometry.radius_m + passage <= nearest < geometry.clearance_m:
            return passage
        return None

    @property
    def prefix(self) -> str:
        """What log lines about the active mission's waypoints start with: nothing for the
        lanes (their indices are the plan's), else ``revisit `` or ``escape ``."""
        if self.active is self.main:
            return ""
        return "escape " if self.escaping else "revisit "

    @property
    def escaping(self) -> bool:
        """Whether the active mission is an escape from a dead end."""
        return self._suspended is not None

    def escape_heading(
        self, x_m: float, y_m: float, margin_m: float = ESCAPE_STEP_M
    ) -> EscapeStep | None:
        """While escaping, where VFH+ answers "blocked" (the vehicle is inside r_rs of what B2's
        grid holds): a step on the bearing to the escape path's guidance target, if a step of
        ``margin_m`` along it keeps r_r + ``margin_m`` from every point of every confirmed
        echo cell (the path was planned on them with r_r + d_s / 2); else None. B1 then steps
        along its own path, one avoid step at a time, pinging ahead as always, until VFH+ can
        answer again. The face may lie anywhere in an echo cell: measured from the cells'
        centres, a step kept 1.5 m from them passed a rectangle's corner at 0.48 m (ideal
        ``mixed`` 68, with the passages' d_s), so the test adds half the cell's diagonal.

        A vehicle already nearer than that stays where it is until the escape's legs run out
        of time. Stepping it back out along the bearing that gains the most clearance (as
        ArduPilot's avoidance backs away, ``AVOID_BACKUP_SPD``) ended a 7,300 s hover on ideal
        ``mixed`` 68, but on ``traps`` 360, never flown before, it led the vehicle into a 3.9 m
        gap between two C's arms where no step gained, and it hovered 73,000 s there (coverage
        0.986, for 0.999 without it); so it is not done."""
        if not self.escaping or self.revisits is None:
            return None
        geometry = self.revisits.geometry
        echoes = self.active.echoes
        tx, ty = self.active.guidance_target(x_m, y_m)
        heading = bearing_deg(x_m, y_m, tx, ty)
        ux, uy = bearing_vector(heading)
        ax, ay = x_m + margin_m * ux, y_m + margin_m * uy
        keep = geometry.radius_m + margin_m + echoes.cell_m * math.sqrt(0.5)
        if echoes.confirmed_within(ax, ay, keep):
            return None
        return EscapeStep(heading, keep + margin_m, margin_m)

    def summary(self) -> dict[str, Any] | None:
        return None if self.revisits is None else self.revisits.summary(self.rounds)
