"""Flying a mission file in SIL: the scenario it makes (its no-go zones as obstacles B1 is told
of, ``--obstacles`` as obstacles it is not), the run directory's record, and the ping record."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from protocol.tomlconf import ConfigError
from sim.backend import PING_COLUMNS, make_backend
from sim.missionrun import is_mission_file, prepare_run, scenario_from_mission
from sim.scenario import loads_scenario
from sim.world import PolygonObstacle

MISSION = """
name = "basin"
swath_m = 5.0
overlap = 0.2
lane_heading_deg = 90.0
area = [[0.0, 0.0], [80.0, 0.0], [80.0, 50.0], [0.0, 50.0]]
start = [4.0, 4.0]
[datum]
lat_deg = 59.41
lon_deg = 10.49
[[nogo]]
name = "pier"
polygon = [[30.0, 20.0], [40.0, 20.0], [40.0, 30.0], [30.0, 30.0]]
"""

OBSTACLES = """
[[obstacles]]
type = "circle"
center = [60.0, 10.0]
radius_m = 2.0
"""


@pytest.fixture
def mission(tmp_path: Path) -> Path:
    path = tmp_path / "basin.toml"
    path.write_text(MISSION)
    return path


def test_a_mission_file_makes_a_scenario_with_its_nogo_zones(mission: Path, tmp_path: Path):
    """GIVEN a mission file with one no-go zone and an obstacles file with one rock
    WHEN the scenario is built
    THEN the world holds the rock then the pier, B1's mission names only the pier as no-go, the
    swath, overlap and lane heading carry over, and the scenario file round-trips."""
    (tmp_path / "rocks.toml").write_text(OBSTACLES)
    scenario = scenario_from_mission(mission, tmp_path / "rocks.toml")
    pier = ((30.0, 20.0), (40.0, 20.0), (40.0, 30.0), (30.0, 30.0))
    assert len(scenario.world.obstacles) == 2
    assert scenario.world.obstacles[1] == PolygonObstacle(pier)
    spec = scenario.mission_spec()
    assert spec.nogo_zones == (pier,)
    assert (spec.swath_m, spec.overlap, spec.lane_heading_deg) == (5.0, 0.2, 90.0)
    assert scenario.world.signed_distance_m(35.0, 25.0) < 0.0  # inside the pier
    from sim.scenario import dumps_scenario

    assert loads_scenario(dumps_scenario(scenario)) == scenario


def test_prepare_run_leaves_mission_and_scenario_in_the_run(mission: Path, tmp_path: Path):
    out = tmp_path / "run"
    scenario, flown = prepare_run(str(mission), None, out)
    assert flown == str((out / "scenario.toml").resolve())
    assert (out / "mission.toml").read_text() == MISSION
    assert loads_scenario((out / "scenario.toml").read_text()) == scenario
    scenario, flown = prepare_run("paper-p2p", None, tmp_path / "run2")
    assert flown is None and (tmp_path / "run2" / "scenario.toml").exists()
    assert not (tmp_path / "run2" / "mission.toml").exists()
    assert is_mission_file(mission) and not is_mission_file(tmp_path / "run2" / "scenario.toml")


def test_an_obstacles_file_with_other_keys_is_refused(mission: Path, tmp_path: Path) -> None:
    bad = tmp_path / "rocks.toml"
    bad.write_text("[sonar]\nmax_range_m = 10.0\n")
    with pytest.raises(ConfigError) as caught:
        scenario_from_mission(mission, bad)
    assert str(caught.value) == (
        f"{bad}: sonar: unknown key (an obstacles file holds [[obstacles]])"
    )


def test_the_backend_records_every_reading_b1_gets(mission: Path, tmp_path: Path) -> None:
    """GIVEN the sim backend on the mission, the vehicle facing the pier from 10 m
    WHEN it pings five times and closes
    THEN pings.csv has five rows with B1's pose, and each echo lies on the pier's face."""
    scenario_path = tmp_path / "run" / "scenario.toml"
    prepare_run(str(mission), None, tmp_path / "run")
    backend = make_backend(str(scenario_path), out_dir=str(tmp_path / "out"))
    backend.resume_at(35.0, 10.0, 0.0, 0.0)
    readings = [backend.sonar.ping() for _ in range(5)]
    backend.close()
    with open(tmp_path / "out" / "pings.csv", newline="") as handle:
        rows = list(csv.reader(handle))
    assert tuple(rows[0]) == PING_COLUMNS
    assert len(rows) == 1 + len([r for r in readings if r is not None]) == 6
    for row in rows[1:]:
        assert (float(row[1]), float(row[2])) == (35.0, 10.0)
        assert float(row[5]) == pytest.approx(10.0, abs=0.01)


def test_b1_sim_backend_flies_a_mission_file_directly(mission: Path) -> None:
    """GIVEN a mission file WHEN B1's sim backend is made from it (``auh-b1 --backend sim
    --scenario mission.toml``) THEN B1's mission names the pier as no-go and the realistic
    profile, when asked for, sets the sonar."""
    backend = make_backend(str(mission), profile="realistic")
    assert backend.mission.nogo_zones == (((30.0, 20.0), (40.0, 20.0), (40.0, 30.0), (30.0, 30.0)),)
    assert backend.scenario.profile == "realistic" and backend.sonar.config.beam_width_deg == 10.0
    backend.close()
