"""The checks every generated world passes, on top of the scenario loader's own.

:func:`validate` is run by :func:`sim.worlds.generate` on each world it returns and by the
tests on worlds read back from files. It raises :class:`WorldError` naming the world and the
problem.
"""

from __future__ import annotations

import math
from itertools import combinations

from sim.scenario import Scenario
from sim.worlds.base import (
    ROUND_M,
    START_CLEAR_M,
    START_INSET_M,
    Rules,
    angle_between_deg,
    plan_for,
)
from sim.worlds.base import lane_heading_deg as lane_bearing_deg
from sim.worlds.catalog import BASE
from sim.worlds.mixed import RULES as MIXED_RULES
from sim.worlds.shapes_geo import apart, lies_inside, point_distance_m

FAMILY_NAMES = (*BASE, "mixed")
"""Every family, in the issue's order."""


class WorldError(ValueError):
    """A generated world that breaks its family's rules; the message names it and the rule."""


def rules_of(scenario: Scenario, family: str) -> Rules:
    """The rules ``scenario`` must obey as a world of ``family``: its own, or for ``mixed`` those
    of the family its name (``mixed-N-FAMILY``) says was drawn."""
    if family not in FAMILY_NAMES:
        raise WorldError(f"unknown family {family!r} (known: {', '.join(FAMILY_NAMES)})")
    if family != "mixed":
        return BASE[family].RULES
    drawn = scenario.name.rpartition("-")[2]
    if drawn in BASE:
        return BASE[drawn].RULES
    return MIXED_RULES


def validate(scenario: Scenario, family: str) -> None:
    """Check a world of ``family`` (a Scenario, so the loader's checks have passed): the start
    is inside the area with every obstacle at least r_r + d_s away; the start lies on the first
    lane of the plan B1 will fly, within ``START_INSET_M`` of its start and heading along it;
    obstacles lie inside the area or cross its edge, and overlap or not, as the family's
    :class:`Rules` say. Raises :class:`WorldError`."""
    rules = rules_of(scenario, family)
    name = scenario.name

    def fail(problem: str) -> WorldError:
        return WorldError(f"{name} ({family}): {problem}")

    world = scenario.world
    sx, sy = scenario.start_x_m, scenario.start_y_m
    if not world.contains(sx, sy):
        raise fail(f"the start ({sx}, {sy}) is outside the area")
    for index, obstacle in enumerate(world.obstacles):
        d = point_distance_m(obstacle, sx, sy)
        if d < START_CLEAR_M - 1e-9:
            raise fail(f"obstacles[{index}] is {d:.2f} m from the start (< {START_CLEAR_M} m)")
        if rules.edge == "inside" and not lies_inside(obstacle, world.area):
            raise fail(f"obstacles[{index}] crosses the area's edge")
    if not rules.overlap:
        for (i, a), (j, b) in combinations(enumerate(world.obstacles), 2):
            if not apart(a, b):
                raise fail(f"obstacles[{i}] and obstacles[{j}] overlap")
    spec = scenario.mission_spec()
    plan = plan_for(world.area, (sx, sy), spec.lane_heading_deg)
    first = plan.lanes[0]
    off = math.hypot(sx - first.start_x_m, sy - first.start_y_m)
    if off > START_INSET_M + ROUND_M:
        raise fail(f"the start is {off:.2f} m from the first lane's start (> {START_INSET_M} m)")
    if angle_between_deg(scenario.start_heading_deg, lane_bearing_deg(first)) > 1e-3:
        raise fail("the start heading is not along the first lane")
