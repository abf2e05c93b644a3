"""``auh-sil check FILE.toml``: load a scenario or a mission file with every check a run makes,
and print what would be flown: the area, the obstacles, the lanes and the planned length (the
plan B1 itself makes, :func:`controller_b1.loop.plan_waypoints`). Nothing is started. Exit 0, or
2 with the loader's message naming the file and the key.
"""

from __future__ import annotations

import argparse
import sys

from controller_b1 import coverage
from controller_b1.config import B1Config
from controller_b1.loop import plan_waypoints
from controller_b1.planar import signed_area
from protocol.tomlconf import ConfigError
from sim.missionrun import is_mission_file, scenario_from_mission
from sim.scenario import Scenario, load_scenario
from sim.supervisor import EXIT_OK, EXIT_USAGE


def add_parser(commands: argparse._SubParsersAction) -> None:
    check = commands.add_parser("check", help="validate a scenario or mission file, no run")
    check.add_argument("file", help="a built-in scenario name, a scenario file or a mission file")
    check.add_argument("--obstacles", help="[[obstacles]] to add, as auh-sil run takes them")


def summary(scenario: Scenario) -> list[str]:
    """The lines ``auh-sil check`` prints for a loaded scenario."""
    spec = scenario.mission_spec()
    area = scenario.world.area
    xs, ys = [p[0] for p in area], [p[1] for p in area]
    waypoints = plan_waypoints(spec, B1Config())
    start = (spec.start_x_m, spec.start_y_m)
    lanes = sum(1 for w in waypoints if w.kind == "lane_end")
    known = len(scenario.nogo)
    spacing = 2.0 * (1.0 - spec.overlap) * spec.swath_m
    if spec.target is not None:
        plan = f"a point-to-point leg of {len(waypoints)} waypoints"
    else:
        heading = spec.lane_heading_deg
        if heading is None:
            heading = coverage.default_lane_heading_deg(area)
        plan = f"{lanes} lanes {spacing:g} m apart along {heading:.1f} deg"
    return [
        f"area: {abs(signed_area(area)):.1f} m^2, {len(area)} points, "
        f"{max(xs) - min(xs):.1f} x {max(ys) - min(ys):.1f} m",
        f"obstacles: {len(scenario.world.obstacles)} ({known} known no-go zone(s), "
        f"{len(scenario.world.obstacles) - known} unknown)",
        f"plan: {plan}, {len(waypoints)} waypoints, planned length "
        f"{coverage.planned_length_m(waypoints, start):.1f} m",
        f"start: ({spec.start_x_m:g}, {spec.start_y_m:g}) heading {spec.start_heading_deg:g} deg",
    ]


def run(args: argparse.Namespace) -> int:
    try:
        if is_mission_file(args.file):
            scenario = scenario_from_mission(args.file, args.obstacles)
            kind = "mission file"
        else:
            scenario = load_scenario(args.file)
            kind = "scenario"
            if args.obstacles:
                raise ConfigError("--obstacles: only with a mission file here")
        lines = summary(scenario)
    except (ConfigError, ValueError) as exc:
        print(f"auh-sil: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    print(f"{args.file}: OK: {kind} {scenario.name!r}")
    for line in lines:
        print(f"  {line}")
    return EXIT_OK
