"""Flying a mission file (:mod:`controller_b1.missionfile`) in SIL: the scenario it makes, and
what a run directory keeps of it.

``auh-sil run mission.toml [--obstacles FILE.toml]`` builds a :class:`sim.scenario.Scenario`
from the mission file: its area, start, swath, overlap and lane heading, its known no-go zones
(which B1 is told of, and which the simulated world holds as obstacles, so the sonar finds them),
plus the unknown obstacles of ``--obstacles`` (a file of ``[[obstacles]]`` tables as in a
scenario). The vehicle and the sonar take the sim profile's defaults.

Every run directory gets ``scenario.toml``, the scenario as flown (for the host's exporters),
and a run of a mission file also a copy of it as ``mission.toml``, so that its datum travels with
the run: ``auh-mission export RUN_DIR`` projects the run back to WGS84 from it.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from controller_b1.missionfile import load_mission_file
from protocol.tomlconf import ConfigError, read_toml
from sim.scenario import Scenario, dumps_scenario, load_scenario, scenario_from_table

MISSION_NAME = "mission.toml"
SCENARIO_NAME = "scenario.toml"


def is_mission_file(name_or_path: str | Path) -> bool:
    """Whether a ``.toml`` file is a mission file: its top level has ``swath_m`` (required in a
    mission file, unknown to a scenario, whose swath is ``[coverage]``'s)."""
    path = Path(name_or_path)
    if path.suffix != ".toml" or not path.is_file():
        return False
    return "swath_m" in read_toml(path)


def read_obstacles(path: str | Path) -> list[Any]:
    """The ``[[obstacles]]`` tables of an obstacles file (nothing else is allowed in it)."""
    table = read_toml(path)
    for key in table:
        if key != "obstacles":
            raise ConfigError(f"{path}: {key}: unknown key (an obstacles file holds [[obstacles]])")
    obstacles = table.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise ConfigError(f"{path}: obstacles: expected an array of tables ([[obstacles]])")
    return obstacles


def scenario_from_mission(
    mission_path: str | Path,
    obstacles_path: str | Path | None = None,
    profile: str | None = None,
) -> Scenario:
    """The scenario a mission file makes (see the module docstring), with ``profile``'s vehicle
    and sonar (absent: ``ideal``). Raises ConfigError."""
    mission = load_mission_file(mission_path)
    spec = mission.spec
    coverage: dict[str, Any] = {"swath_m": spec.swath_m, "overlap": spec.overlap}
    if spec.lane_heading_deg is not None:
        coverage["lane_heading_deg"] = spec.lane_heading_deg % 360.0
    table: dict[str, Any] = {
        "name": spec.name,
        "area": {"points": [list(p) for p in spec.area_points]},
        "start": {
            "x_m": spec.start_x_m,
            "y_m": spec.start_y_m,
            "heading_deg": spec.start_heading_deg,
        },
        "coverage": coverage,
        "nogo": [{"name": z.name, "polygon": [list(p) for p in z.polygon]} for z in mission.nogo],
    }
    if obstacles_path is not None:
        table["obstacles"] = read_obstacles(obstacles_path)
    source = str(mission_path) if obstacles_path is None else f"{mission_path} + {obstacles_path}"
    return scenario_from_table(table, source, profile)


def prepare_run(
    name_or_path: str, obstacles: Path | None, out_dir: Path
) -> tuple[Scenario, str | None]:
    """Load what ``auh-sil run`` was given and leave its record in ``out_dir``. Returns the
    scenario and, when B1 must fly the written ``scenario.toml`` instead of what it was given
    (a mission file, or extra obstacles), that file's path; None otherwise."""
    flown: str | None = None
    mission = is_mission_file(name_or_path)
    if mission:
        scenario = scenario_from_mission(name_or_path, obstacles)
        flown = str((out_dir / SCENARIO_NAME).resolve())
    else:
        scenario = load_scenario(name_or_path)
        if obstacles is not None:
            table = read_toml(scenario.source)
            table["obstacles"] = [*table.get("obstacles", []), *read_obstacles(obstacles)]
            scenario = scenario_from_table(table, f"{scenario.source} + {obstacles}")
            flown = str((out_dir / SCENARIO_NAME).resolve())
    # Only once everything has loaded: a broken input leaves no run directory behind.
    out_dir.mkdir(parents=True, exist_ok=True)
    if mission:
        shutil.copyfile(name_or_path, out_dir / MISSION_NAME)
    (out_dir / SCENARIO_NAME).write_text(dumps_scenario(scenario), encoding="utf-8")
    return scenario, flown
