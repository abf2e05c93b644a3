"""Scenario files: built-ins, the TOML round trip, and every broken-file message."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import sim
import sim.scenario
from protocol.tomlconf import ConfigError
from sim.scenario import builtin_names, dumps_scenario, load_scenario, loads_scenario
from sim.sonar import SonarConfig
from sim.vehicle import VehicleConfig
from sim.world import CircleObstacle, PolygonObstacle

GOOD = """
name = "good"
seed = 3

[area]
width_m = 60.0
height_m = 40.0

[start]
x_m = 4.0
y_m = 2.0
heading_deg = 0.0

[[obstacles]]
type = "circle"
center = [30.0, 20.0]
radius_m = 3.0
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


def error_of(tmp_path: Path, text: str) -> str:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    return str(info.value)


def test_builtins_load() -> None:
    """GIVEN the scenario directory
    WHEN every built-in is loaded by name (also through sim.load_scenario)
    THEN the four paper reconstructions are there, with Table 1's vehicle and sonar."""
    assert builtin_names() == ["open", "paper-case1", "paper-case2", "paper-p2p"]
    for name in builtin_names():
        scenario = sim.load_scenario(name)
        assert scenario.name == name
        assert scenario.vehicle.radius_m == 1.0 and scenario.vehicle.max_speed_mps == 0.8
        assert scenario.sonar.max_range_m == 15.0
        assert scenario.coverage.lane_spacing_m == pytest.approx(8.0)
        spec = scenario.mission_spec()
        assert spec.area_points == scenario.world.area
        assert (spec.start_x_m, spec.start_y_m) == (scenario.start_x_m, scenario.start_y_m)


def test_builtins_relate_as_the_paper_describes() -> None:
    """GIVEN the built-ins
    WHEN they are compared
    THEN case2 repeats case1's area and first obstacle and adds one; open is that area empty;
    p2p heads north at a target straight ahead, the obstacle on the line but centred east of it
    and first echoing at about 15 m from start + 8 m."""
    case1, case2, empty = (load_scenario(n) for n in ("paper-case1", "paper-case2", "open"))
    assert case2.world.area == case1.world.area == empty.world.area
    assert case2.world.obstacles[0] == case1.world.obstacles[0]
    assert len(case1.world.obstacles) == 1 and len(case2.world.obstacles) == 2
    assert empty.world.obstacles == ()
    p2p = load_scenario("paper-p2p")
    assert p2p.start_heading_deg == 0.0 and p2p.target is not None
    assert p2p.target[0] == p2p.start_x_m and p2p.target[1] - p2p.start_y_m >= 60.0
    (rock,) = p2p.world.obstacles
    assert isinstance(rock, CircleObstacle) and rock.center[0] > p2p.start_x_m
    first_echo = p2p.world.ray_m(p2p.start_x_m, p2p.start_y_m, 0.0, 100.0)
    assert first_echo is not None and 20.0 < first_echo < 30.0


def test_round_trip(tmp_path: Path) -> None:
    """GIVEN every built-in and a file using every feature (concave area, clockwise polygon,
    target, overrides)
    WHEN each is written to TOML and read back
    THEN the result equals the original."""
    full = """
name = "everything"
seed = 11
[area]
points = [[0, 0], [50, 0], [50, 30], [30, 30], [30, 50], [0, 50]]
[start]
x_m = 5.0
y_m = 5.0
heading_deg = 123.25
[target]
x_m = 10.0
y_m = 45.0
[coverage]
swath_m = 4.5
overlap = 0.1
[vehicle]
accel_mps2 = 0.35
current_east_mps = 0.05
[sonar]
beam_width_deg = 6.0
range_noise_sd_m = 0.02
boundary_echo = true
[[obstacles]]
type = "polygon"
points = [[20, 20], [20, 25], [25, 25], [25, 20]]
[[obstacles]]
type = "circle"
center = [48.0, 10.0]
radius_m = 4.0
"""
    originals = [load_scenario(name) for name in builtin_names()]
    originals.append(loads_scenario(full, "everything.toml"))
    for original in originals:
        path = tmp_path / f"{original.name}.toml"
        path.write_text(dumps_scenario(original))
        again = load_scenario(path)
        assert again == original
        assert again.source == str(path)
    everything = originals[-1]
    assert isinstance(everything.world.obstacles[0], PolygonObstacle)
    assert everything.world.obstacles[0].points == (
        (25.0, 20.0),
        (25.0, 25.0),
        (20.0, 25.0),
        (20.0, 20.0),
    )
    assert everything.sonar.boundary_echo is True and everything.vehicle.accel_mps2 == 0.35


def test_missing_key(tmp_path: Path) -> None:
    """GIVEN files without [start], without start.y_m, and without a name
    WHEN loaded
    THEN each error names the file and the missing key."""
    no_start = GOOD.replace("[start]\nx_m = 4.0\ny_m = 2.0\nheading_deg = 0.0\n", "")
    path = tmp_path / "scenario.toml"
    assert error_of(tmp_path, no_start) == f"{path}: start: missing"
    assert error_of(tmp_path, GOOD.replace("y_m = 2.0\n", "")) == f"{path}: start.y_m: missing"
    assert error_of(tmp_path, GOOD.replace('name = "good"\n', "")) == f"{path}: name: missing"
    no_radius = GOOD.replace("radius_m = 3.0\n", "")
    assert error_of(tmp_path, no_radius) == f"{path}: obstacles[0].radius_m: missing"


def test_wrong_type(tmp_path: Path) -> None:
    """GIVEN files with a string for a number, a number for a point, and a table for obstacles
    WHEN loaded
    THEN each error names the file, the key and what was expected."""
    path = tmp_path / "scenario.toml"
    assert (
        error_of(tmp_path, GOOD.replace("x_m = 4.0", 'x_m = "four"'))
        == f"{path}: start.x_m: expected a number, got 'four'"
    )
    assert (
        error_of(tmp_path, GOOD.replace("center = [30.0, 20.0]", "center = 30.0"))
        == f"{path}: obstacles[0].center: expected an array, got 30.0"
    )
    assert (
        error_of(tmp_path, GOOD.replace("seed = 3", "seed = 3.5"))
        == f"{path}: seed: expected an integer, got 3.5"
    )
    as_table = GOOD.replace("[[obstacles]]", "[obstacles]")
    assert (
        error_of(tmp_path, as_table)
        == f"{path}: obstacles: expected an array of tables ([[obstacles]])"
    )


def test_unknown_key(tmp_path: Path) -> None:
    """GIVEN files with a typo in [sonar], at the top level, and in an obstacle
    WHEN loaded
    THEN each error names the file and the unknown key."""
    path = tmp_path / "scenario.toml"
    sonar_typo = GOOD + "[sonar]\nmax_range = 20.0\n"
    assert error_of(tmp_path, sonar_typo) == f"{path}: sonar.max_range: unknown key"
    assert error_of(tmp_path, "speed = 1\n" + GOOD) == f"{path}: speed: unknown key"
    assert (
        error_of(tmp_path, GOOD.replace("radius_m = 3.0", "radius_m = 3.0\nheight_m = 2.0"))
        == f"{path}: obstacles[0].height_m: unknown key"
    )


def test_polygon_with_fewer_than_three_points(tmp_path: Path) -> None:
    """GIVEN an obstacle polygon with 2 points and an area with 2 points
    WHEN loaded
    THEN the error names the polygon's points key and says 3 are needed."""
    path = tmp_path / "scenario.toml"
    two = GOOD + '[[obstacles]]\ntype = "polygon"\npoints = [[1.0, 1.0], [5.0, 5.0]]\n'
    assert (
        error_of(tmp_path, two)
        == f"{path}: obstacles[1].points: a polygon needs at least 3 points, got 2"
    )
    area = GOOD.replace("width_m = 60.0\nheight_m = 40.0", "points = [[0, 0], [10, 10]]")
    assert (
        error_of(tmp_path, area) == f"{path}: area.points: a polygon needs at least 3 points, got 2"
    )


def test_degenerate_and_self_crossing_polygons(tmp_path: Path) -> None:
    """GIVEN a collinear polygon and a bow-tie
    WHEN loaded
    THEN each is refused with its reason."""
    path = tmp_path / "scenario.toml"
    flat = GOOD + '[[obstacles]]\ntype = "polygon"\npoints = [[1, 10], [5, 10], [9, 10]]\n'
    assert (
        error_of(tmp_path, flat)
        == f"{path}: obstacles[1].points: the polygon has no area (its points are collinear)"
    )
    bow = (
        GOOD
        + '[[obstacles]]\ntype = "polygon"\npoints = [[10, 30], [20, 35], [20, 30], [10, 35]]\n'
    )
    assert (
        error_of(tmp_path, bow)
        == f"{path}: obstacles[1].points: edges 0 and 2 cross (not a simple polygon)"
    )


def test_obstacle_entirely_outside_the_area(tmp_path: Path) -> None:
    """GIVEN a circle and a polygon beyond the area, and one of each straddling its edge
    WHEN loaded
    THEN the outside ones are refused by index; the straddling ones load."""
    path = tmp_path / "scenario.toml"
    far_circle = GOOD.replace("center = [30.0, 20.0]", "center = [70.0, 20.0]")
    assert error_of(tmp_path, far_circle) == f"{path}: obstacles[0]: entirely outside the area"
    far_polygon = GOOD + (
        '[[obstacles]]\ntype = "polygon"\npoints = [[61, 0], [70, 0], [70, 10], [61, 10]]\n'
    )
    assert error_of(tmp_path, far_polygon) == f"{path}: obstacles[1]: entirely outside the area"
    touching = GOOD.replace("center = [30.0, 20.0]", "center = [63.0, 20.0]")
    assert error_of(tmp_path, touching) == f"{path}: obstacles[0]: entirely outside the area"
    straddling = GOOD.replace("center = [30.0, 20.0]", "center = [62.0, 20.0]") + (
        '[[obstacles]]\ntype = "polygon"\npoints = [[20, 35], [30, 35], [30, 45], [20, 45]]\n'
    )
    scenario = load_scenario(write(tmp_path, straddling))
    assert len(scenario.world.obstacles) == 2
    covering = GOOD + (
        '[[obstacles]]\ntype = "polygon"\npoints = [[-5, 30], [65, 30], [65, 45], [-5, 45]]\n'
    )
    assert len(load_scenario(write(tmp_path, covering)).world.obstacles) == 2


def test_start_inside_an_obstacle(tmp_path: Path) -> None:
    """GIVEN a start inside the circle, a start whose 1 m disk overlaps it, and one just clear
    WHEN loaded
    THEN the first two are refused naming the obstacle; the disk may touch it exactly."""
    path = tmp_path / "scenario.toml"
    inside = GOOD.replace("x_m = 4.0\ny_m = 2.0", "x_m = 30.0\ny_m = 21.0")
    assert error_of(tmp_path, inside) == f"{path}: start: (30.0, 21.0) is inside obstacles[0]"
    overlap = GOOD.replace("x_m = 4.0\ny_m = 2.0", "x_m = 30.0\ny_m = 23.5")
    assert (
        error_of(tmp_path, overlap)
        == f"{path}: start: the vehicle (radius 1.0 m) at (30.0, 23.5) overlaps obstacles[0]"
    )
    touching = GOOD.replace("x_m = 4.0\ny_m = 2.0", "x_m = 30.0\ny_m = 24.0")
    assert load_scenario(write(tmp_path, touching)).start_y_m == 24.0


def test_other_refusals(tmp_path: Path) -> None:
    """GIVEN files with a bad obstacle type, both area forms, half a rectangle, a heading of
    360, a start outside the area, and a target in an obstacle
    WHEN loaded
    THEN each is refused with its key and problem."""
    path = tmp_path / "scenario.toml"
    cases = {
        GOOD.replace('type = "circle"', 'type = "square"'): (
            "obstacles[0].type: expected one of polygon, circle, got 'square'"
        ),
        GOOD.replace("height_m = 40.0", "height_m = 40.0\npoints = [[0, 0], [1, 0], [0, 1]]"): (
            "area: give width_m and height_m, or points, not both"
        ),
        GOOD.replace("height_m = 40.0", ""): "area.height_m: missing",
        GOOD.replace("heading_deg = 0.0", "heading_deg = 360.0"): (
            "start.heading_deg: must be in [0, 360), got 360.0"
        ),
        GOOD.replace("x_m = 4.0", "x_m = -4.0"): "start: (-4.0, 2.0) is outside the area",
        GOOD + "[target]\nx_m = 30.0\ny_m = 20.0\n": "target: (30.0, 20.0) is inside obstacles[0]",
        GOOD + "[sonar]\ndropout_prob = 1.5\n": "sonar.dropout_prob: must be <= 1.0, got 1.5",
        GOOD + "[vehicle]\nradius_m = 0.0\n": "vehicle.radius_m: must be > 0.0, got 0.0",
    }
    for text, message in cases.items():
        assert error_of(tmp_path, text) == f"{path}: {message}"


def test_unknown_name_and_bad_toml(tmp_path: Path) -> None:
    """GIVEN an unknown built-in name and a file that is not TOML
    WHEN loaded
    THEN the errors say so and list the built-ins."""
    with pytest.raises(ConfigError) as info:
        load_scenario("paper-case9")
    assert str(info.value) == (
        "paper-case9: unknown scenario (built-in: open, paper-case1, paper-case2, paper-p2p; "
        "or give a .toml path)"
    )
    with pytest.raises(ConfigError, match=r"scenario\.toml: not valid TOML"):
        load_scenario(write(tmp_path, "name = \n"))


def test_area_forms_and_orientation() -> None:
    """GIVEN a rectangle by size and a clockwise concave polygon by points
    WHEN loaded
    THEN both areas come out counter-clockwise, the rectangle from the origin."""
    rectangle = loads_scenario(GOOD)
    assert rectangle.world.area == ((0.0, 0.0), (60.0, 0.0), (60.0, 40.0), (0.0, 40.0))
    clockwise = GOOD.replace(
        "width_m = 60.0\nheight_m = 40.0",
        "points = [[0, 0], [0, 40], [30, 40], [30, 20], [60, 20], [60, 0]]",
    ).replace("center = [30.0, 20.0]", "center = [40.0, 10.0]")
    area = loads_scenario(clockwise).world.area
    signed = sum(
        area[i][0] * area[(i + 1) % len(area)][1] - area[(i + 1) % len(area)][0] * area[i][1]
        for i in range(len(area))
    )
    assert signed > 0.0
    assert math.isclose(abs(signed) / 2.0, 30 * 40 + 30 * 20)


def test_documented_example_loads() -> None:
    """GIVEN the full example in sim.scenario's docstring (copied into the README)
    WHEN it is loaded
    THEN it is valid, and its [vehicle] and [sonar] values are exactly the defaults."""
    doc = sim.scenario.__doc__ or ""
    block = doc.split("::\n\n", 1)[1].split("\n\nChecks on load", 1)[0]
    text = "\n".join(line[4:] for line in block.splitlines())
    example = loads_scenario(text, "example.toml")
    assert example.name == "example" and example.target == (4.0, 44.0)
    assert example.vehicle == VehicleConfig() and example.sonar == SonarConfig()
    assert len(example.world.obstacles) == 3  # two [[obstacles]], then the [[nogo]] zone
    assert [zone.name for zone in example.nogo] == ["pier"]
    assert example.mission_spec().nogo_zones == (example.world.obstacles[2].points,)
