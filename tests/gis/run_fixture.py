"""A run directory for the exporter tests, made from an imported mission file: the coverage plan
B1 would fly, a track along it (with one lane end skipped, as an attempted waypoint), two
decisions, and pings along the track that echo off the no-go zone. No processes: the flown
version is the slow end-to-end test."""

from __future__ import annotations

import itertools
import json
import math
import shutil
from pathlib import Path

from controller_b1.coverage import plan_coverage
from controller_b1.missionfile import load_mission_file
from controller_b1.telemetry import DECISIONS_HEADER, TRAJECTORY_HEADER
from sim.backend import PING_COLUMNS
from sim.missionrun import scenario_from_mission
from sim.scenario import dumps_scenario

STEP_M = 0.4
FAN_PINGS = 29


def make_run_dir(mission_path: Path, run_dir: Path) -> dict:
    """Write the run directory; returns what it holds (waypoints, attempted, track)."""
    mission = load_mission_file(mission_path)
    spec = mission.spec
    plan = plan_coverage(
        spec.area_points,
        spec.swath_m,
        (spec.start_x_m, spec.start_y_m),
        spec.overlap,
        spec.lane_heading_deg,
    )
    waypoints = [(w.x_m, w.y_m) for w in plan.waypoints]
    run_dir.mkdir(parents=True)
    shutil.copyfile(mission_path, run_dir / "mission.toml")
    (run_dir / "scenario.toml").write_text(dumps_scenario(scenario_from_mission(mission_path)))
    attempted = [waypoints[3]]
    flown = [(spec.start_x_m, spec.start_y_m), *[w for w in waypoints if w not in attempted]]
    track = []
    for a, b in itertools.pairwise(flown):
        n = max(1, math.ceil(math.dist(a, b) / STEP_M))
        track += [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n)]
    track.append(flown[-1])
    # A hover at step 100 sweeping a fan of 29 pings over heading 90 +- 14 deg.
    track[100:100] = [track[100]] * FAN_PINGS
    modes = ["sweep" if 100 <= i < 100 + FAN_PINGS else "cruise" for i in range(len(track))]
    rows = [",".join(TRAJECTORY_HEADER)]
    rows += [
        f"{0.1 * (i + 1):.2f},{x:.3f},{y:.3f},0.00,{modes[i]}," for i, (x, y) in enumerate(track)
    ]
    (run_dir / "trajectory.csv").write_text("\n".join(rows) + "\n")
    decisions = [
        ",".join(DECISIONS_HEADER),
        f"1,10.00,{track[100][0]:.3f},{track[100][1]:.3f},0.00,0,0,90.00,avoiding,900.0",
        f"2,12.00,{track[120][0]:.3f},{track[120][1]:.3f},90.00,0,0,,blocked,800.0",
    ]
    (run_dir / "decisions.csv").write_text("\n".join(decisions) + "\n")
    (run_dir / "histograms.jsonl").write_text("")
    pings = [",".join(PING_COLUMNS)]
    for i, (x, y) in enumerate(track[:200]):
        fan = 100 <= i < 100 + FAN_PINGS
        bearing = 76.0 + (i - 100) if fan else 90.0
        pings.append(
            f"{0.1 * (i + 1):.2f},{x:.3f},{y:.3f},0.00,{bearing:.2f},{'' if i % 2 else '7.500'}"
        )
    (run_dir / "pings.csv").write_text("\n".join(pings) + "\n")
    record = {
        "waypoints": [list(w) for w in waypoints],
        "attempted_waypoints": [list(w) for w in attempted],
        "completed": True,
    }
    (run_dir / "mission.json").write_text(json.dumps(record))
    (run_dir / "b1.log").write_text(
        "auh-b1 INFO READY mission=harbour\n"
        "auh-b1 INFO progress waypoint=2/50 mode=sweep t_s=10.5\n"
        "auh-b1 WARNING something at t_s=12.0\n"
        "auh-b1 INFO done\n"
    )
    (run_dir / "b2.log").write_text("auh-b2 INFO READY bind=tcp://127.0.0.1:1\n")
    return {
        "waypoints": waypoints,
        "attempted": attempted,
        "track": track,
        "pings": 100,
        "fan": FAN_PINGS,
    }
