"""Scenario files: the world, the start, the mission and the simulator's settings, in TOML.

``sim.load_scenario(name_or_path)`` loads a built-in scenario by name
(``sim/scenarios/<name>.toml``, listed by :func:`builtin_names`) or any file by path. A broken
file fails with a :class:`protocol.tomlconf.ConfigError` saying ``"{file}: {key}: {problem}"``.

The format, in full (every table but ``[area]`` and ``[start]`` is optional; the values shown for
``[coverage]``, ``[vehicle]``, ``[sonar]`` and ``[nav]`` are the ``ideal`` profile's defaults;
:mod:`sim.profiles` says what ``realistic`` changes)::

    name = "example"          # required: what reports and plots call it
    seed = 7                  # optional: seeds the sonar's noise (make_backend's seed wins)
    profile = "ideal"         # optional: the sim profile whose defaults the tables start from

    [area]                    # the survey area: a rectangle from the origin ...
    width_m = 64.0            #   x east, from 0
    height_m = 48.0           #   y north, from 0
    # points = [[0, 0], [64, 0], [64, 30], [40, 48], [0, 48]]   # ... or any simple polygon

    [start]                   # required
    x_m = 4.0
    y_m = 2.0
    heading_deg = 0.0         # clockwise from north, in [0, 360)

    [target]                  # optional: a point-to-point leg (paper section 3.2), no sweep
    x_m = 4.0
    y_m = 44.0

    [coverage]
    swath_m = 5.0             # one-side swath w; lanes 2 (1 - overlap) w apart
    overlap = 0.2             # eta, the paper's 20 %
    # lane_heading_deg = 0.0  # lane direction; absent: along the area's longer side

    [vehicle]
    radius_m = 1.0            # Table 1: diameter 2 m
    max_speed_mps = 0.8       # Table 1
    accel_mps2 = 0.2
    max_yaw_rate_dps = 30.0
    current_east_mps = 0.0    # constant drift
    current_north_mps = 0.0
    heading_time_constant_s = 0.0   # > 0: second-order heading response (0: exact slew)
    heading_overshoot_pct = 0.0
    heading_noise_sd_deg = 0.0      # heading wander about the autopilot's
    heading_noise_time_s = 2.0
    current_speed_min_mps = 0.0     # a current drawn from the seed, in [min, max] ...
    current_speed_max_mps = 0.0
    # current_direction_deg = 45.0  # ... setting towards this (absent: drawn)
    current_variation_sd_mps = 0.0  # slow Gauss-Markov variation of each component
    current_variation_time_s = 600.0

    [sonar]
    max_range_m = 15.0        # Table 1: detection range
    ping_period_s = 0.1
    beam_width_deg = 0.0      # 0: one exact ray
    beam_rays = 5             # rays across a wider beam; the nearest echo wins
    range_noise_sd_m = 0.0
    dropout_prob = 0.0
    spurious_prob = 0.0
    fault_prob = 0.0          # garbage readings (NaN, negative, inf, beyond max), for tests
    boundary_echo = false     # does the area's edge echo?
    mount_bearing_deg = 0.0   # beam angle from the heading, clockwise
    mount_forward_m = 0.0     # transducer offset from the centre
    mount_starboard_m = 0.0
    beam_model = "rays"       # or "cone": the exact nearest return inside the beam
    min_range_m = 0.0         # blanking
    time_of_flight = false    # a ping's call returns 2 r / c later
    sound_speed_mps = 1500.0

    [nav]                     # what B1 sees of its pose (all 0: the truth)
    drift_fraction = 0.0      # RMS position error per metre travelled
    drift_correlation_m = 500.0
    heading_bias_deg = 0.0
    heading_bias_sd_deg = 0.0 # a bias drawn once per run
    heading_noise_sd_deg = 0.0

    [[obstacles]]             # any number, in order (obstacles[0], obstacles[1], ...)
    type = "polygon"
    points = [[26, 20], [32, 21], [33, 26], [28, 28], [25, 25]]   # at least 3, any orientation

    [[obstacles]]
    type = "circle"
    center = [22.0, 23.5]
    radius_m = 1.5

    [[nogo]]                  # known no-go zones (a mission file's): B1 is told of them, and
    name = "pier"             # the world holds each as an obstacle after the [[obstacles]]
    polygon = [[40, 10], [44, 10], [44, 16], [40, 16]]

Checks on load, beyond types and ranges: polygons need at least 3 points, a non-zero area and no
crossing edges; an obstacle may straddle the area's edge but not lie entirely outside it; the
start and the target lie inside the area, and the vehicle's disk there overlaps no obstacle.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controller_b1.drivers import MissionSpec
from controller_b1.missionfile import NoGoZone
from controller_b1.missionfile import _nogo_zones as parse_nogo_zones
from controller_b1.planar import Point, edges_of, signed_area
from protocol.tomlconf import ConfigError, build, field, read_toml
from sim import profiles
from sim.geometry import first_self_crossing, polygon_signed_distance, polygons_overlap
from sim.nav import NavConfig
from sim.sonar import SonarConfig
from sim.vehicle import VehicleConfig
from sim.world import CircleObstacle, Obstacle, PolygonObstacle, World

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
"""Where the built-in scenarios live (installed as package data)."""


@dataclass(frozen=True)
class CoverageConfig:
    """The ``[coverage]`` table: how wide one pass sees, and how much lanes overlap."""

    swath_m: float = field(5.0, min=0.0, min_exclusive=True, max=1000.0)
    """One-side swath w. Our choice (the paper gives no number): 5 m, lanes 8 m apart."""
    overlap: float = field(0.2, min=0.0, max=0.95)
    """eta: the paper's 20 % overlap (section 3.1, w_t = 2 (1 - eta) w)."""
    lane_heading_deg: float | None = field(None, min=0.0, max=360.0)
    """Lane direction, degrees clockwise from north; absent: along the area's longer side."""

    @property
    def lane_spacing_m(self) -> float:
        """w_t = 2 (1 - eta) w (paper section 3.1)."""
        return 2.0 * (1.0 - self.overlap) * self.swath_m


@dataclass(frozen=True)
class _AreaTable:
    width_m: float | None = field(None, min=0.0, min_exclusive=True)
    height_m: float | None = field(None, min=0.0, min_exclusive=True)
    points: tuple[tuple[float, float], ...] | None = None


@dataclass(frozen=True)
class _StartTable:
    x_m: float
    y_m: float
    heading_deg: float


@dataclass(frozen=True)
class _TargetTable:
    x_m: float
    y_m: float


@dataclass(frozen=True)
class _ObstacleKind:
    type: str = field(choices=("polygon", "circle"))


@dataclass(frozen=True)
class _PolygonTable:
    type: str
    points: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class _CircleTable:
    type: str
    center: tuple[float, float]
    radius_m: float = field(min=0.0, min_exclusive=True)


@dataclass(frozen=True)
class _ScenarioTable:
    name: str
    area: _AreaTable
    start: _StartTable
    seed: int | None = field(None, min=0)
    profile: str = field(profiles.IDEAL, choices=profiles.NAMES)
    coverage: CoverageConfig = field(CoverageConfig())
    vehicle: VehicleConfig = field(VehicleConfig())
    sonar: SonarConfig = field(SonarConfig())
    nav: NavConfig = field(NavConfig())


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario. ``source`` names where it came from (not part of equality);
    ``profile`` is the sim profile its tables started from (their values are already in
    ``vehicle``, ``sonar`` and ``nav``)."""

    name: str
    world: World
    start_x_m: float
    start_y_m: float
    start_heading_deg: float
    target: Point | None
    coverage: CoverageConfig
    vehicle: VehicleConfig
    sonar: SonarConfig
    seed: int | None = None
    nav: NavConfig = dataclasses.field(default_factory=NavConfig)
    profile: str = profiles.IDEAL
    source: str = dataclasses.field(default="", compare=False)
    nogo: tuple[NoGoZone, ...] = ()
    """Known no-go zones; each is also the last of ``world.obstacles``, in order."""

    def mission_spec(self) -> MissionSpec:
        """What B1 is asked to do, as ``controller_b1.drivers.MissionSpec``."""
        return MissionSpec(
            name=self.name,
            area_points=self.world.area,
            start_x_m=self.start_x_m,
            start_y_m=self.start_y_m,
            start_heading_deg=self.start_heading_deg,
            target=self.target,
            swath_m=self.coverage.swath_m,
            overlap=self.coverage.overlap,
            lane_heading_deg=self.coverage.lane_heading_deg,
            nogo_zones=tuple(zone.polygon for zone in self.nogo),
        )


def builtin_names() -> list[str]:
    """The built-in scenarios' names, sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def scenario_path(name_or_path: str | Path) -> Path:
    """The file behind a built-in name or a path (a name has no ``.toml`` and no separator)."""
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text or "\\" in text or Path(text).is_file():
        return Path(text)
    path = SCENARIO_DIR / f"{text}.toml"
    if not path.is_file():
        known = ", ".join(builtin_names())
        raise ConfigError(f"{text}: unknown scenario (built-in: {known}; or give a .toml path)")
    return path


def load_scenario(name_or_path: str | Path, profile: str | None = None) -> Scenario:
    """Load and check a built-in scenario by name, or a scenario file by path. ``profile``
    (a :mod:`sim.profiles` name) wins over the file's own ``profile``; absent, the file's, else
    ``ideal``."""
    path = scenario_path(name_or_path)
    return scenario_from_table(read_toml(path), str(path), profile)


def loads_scenario(text: str, source: str = "<string>", profile: str | None = None) -> Scenario:
    """Load and check a scenario from TOML text; ``source`` names it in error messages."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML ({exc})") from None
    return scenario_from_table(table, source, profile)


def with_profile(table: dict[str, Any], source: str, profile: str | None) -> dict[str, Any]:
    """The scenario table with its profile's defaults under the file's own ``[sonar]``,
    ``[vehicle]`` and ``[nav]`` values (the file wins), and ``profile`` set to the one chosen:
    ``profile`` if given, else the file's, else ``ideal``."""
    table = dict(table)
    name = profile if profile is not None else table.get("profile", profiles.IDEAL)
    if profile is None and not isinstance(name, str):
        return table  # the file's own bad value: build() names it
    defaults = profiles.profile_tables(name, source)
    table["profile"] = name
    for section in profiles.TABLES:
        own = table.get(section, {})
        if isinstance(own, dict):
            table[section] = {**defaults[section], **own}
    return table


def scenario_from_table(table: dict[str, Any], source: str, profile: str | None = None) -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML table, checking every key and the geometry;
    ``profile`` as in :func:`load_scenario`."""
    table = with_profile(table, source, profile)
    raw_obstacles = table.pop("obstacles", [])
    raw_target = table.pop("target", None)
    raw_nogo = table.pop("nogo", [])
    top = build(_ScenarioTable, table, source)
    area = _area_points(top.area, source)
    _check_polygon(area, source, "area.points")
    nogo = parse_nogo_zones(raw_nogo, area, source)  # B1's own rules for a mission's zones
    known = tuple(PolygonObstacle(zone.polygon) for zone in nogo)
    world = World(area, _obstacles(raw_obstacles, area, source) + known)
    target = None
    if raw_target is not None:
        t = build(_TargetTable, raw_target, source, "target")
        target = (t.x_m, t.y_m)
    start = top.start
    if not 0.0 <= start.heading_deg < 360.0:
        raise ConfigError(
            f"{source}: start.heading_deg: must be in [0, 360), got {start.heading_deg}"
        )
    check_place(world, start.x_m, start.y_m, top.vehicle.radius_m, source, "start")
    if target is not None:
        check_place(world, target[0], target[1], top.vehicle.radius_m, source, "target")
    return Scenario(
        name=top.name,
        world=world,
        start_x_m=start.x_m,
        start_y_m=start.y_m,
        start_heading_deg=start.heading_deg,
        target=target,
        coverage=top.coverage,
        vehicle=top.vehicle,
        sonar=top.sonar,
        seed=top.seed,
        nav=top.nav,
        profile=top.profile,
        source=source,
        nogo=nogo,
    )


def _area_points(area: _AreaTable, source: str) -> tuple[Point, ...]:
    """The area polygon from either ``width_m`` and ``height_m`` or ``points``."""
    has_size = area.width_m is not None or area.height_m is not None
    if has_size and area.points is not None:
        raise ConfigError(f"{source}: area: give width_m and height_m, or points, not both")
    if area.points is not None:
        return area.points
    if area.width_m is None or area.height_m is None:
        missing = "height_m" if area.width_m is not None else "width_m"
        if not has_size:
            raise ConfigError(f"{source}: area: give width_m and height_m, or points")
        raise ConfigError(f"{source}: area.{missing}: missing")
    w, h = area.width_m, area.height_m
    return ((0.0, 0.0), (w, 0.0), (w, h), (0.0, h))


def _check_polygon(points: tuple[Point, ...], source: str, where: str) -> None:
    """A polygon needs at least 3 points, no crossing edges and a non-zero area."""
    if len(points) < 3:
        raise ConfigError(
            f"{source}: {where}: a polygon needs at least 3 points, got {len(points)}"
        )
    crossing = first_self_crossing(points)
    if crossing is not None:
        i, j = crossing
        raise ConfigError(f"{source}: {where}: edges {i} and {j} cross (not a simple polygon)")
    if abs(signed_area(points)) <= 1e-9:
        raise ConfigError(f"{source}: {where}: the polygon has no area (its points are collinear)")


def _obstacles(raw: Any, area: tuple[Point, ...], source: str) -> tuple[Obstacle, ...]:
    """Each ``[[obstacles]]`` table, type-checked, and checked to reach into the area."""
    if not isinstance(raw, list) or not all(isinstance(item, dict) for item in raw):
        raise ConfigError(f"{source}: obstacles: expected an array of tables ([[obstacles]])")
    area_edges = edges_of(area)
    out: list[Obstacle] = []
    for index, item in enumerate(raw):
        where = f"obstacles[{index}]"
        kind = build(
            _ObstacleKind, {"type": item.get("type")} if "type" in item else {}, source, where
        )
        obstacle: Obstacle
        if kind.type == "polygon":
            poly = build(_PolygonTable, item, source, where)
            _check_polygon(poly.points, source, f"{where}.points")
            obstacle = PolygonObstacle(poly.points)
            inside = polygons_overlap(obstacle.points, area)
        else:
            circle = build(_CircleTable, item, source, where)
            obstacle = CircleObstacle(circle.center, circle.radius_m)
            cx, cy = obstacle.center
            inside = polygon_signed_distance(cx, cy, area, area_edges) < obstacle.radius_m
        if not inside:
            raise ConfigError(f"{source}: {where}: entirely outside the area")
        out.append(obstacle)
    return tuple(out)


def check_place(
    world: World, x_m: float, y_m: float, radius_m: float, source: str, key: str
) -> None:
    """The vehicle must be able to sit at (x_m, y_m): inside the area, its disk clear of every
    obstacle (touching is allowed)."""
    if not world.contains(x_m, y_m):
        raise ConfigError(f"{source}: {key}: ({x_m}, {y_m}) is outside the area")
    for index, distance in enumerate(world.obstacle_distances_m(x_m, y_m)):
        if distance < 0.0:
            raise ConfigError(f"{source}: {key}: ({x_m}, {y_m}) is inside obstacles[{index}]")
        if distance < radius_m:
            raise ConfigError(
                f"{source}: {key}: the vehicle (radius {radius_m} m) at ({x_m}, {y_m}) "
                f"overlaps obstacles[{index}]"
            )


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write {value!r} to TOML")
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _toml_table(name: str, config: Any, reference: Any = None) -> list[str]:
    """``[name]`` and its settings; with ``reference``, only those that differ from it (and
    nothing at all when none does)."""
    lines = [f"[{name}]"]
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if reference is not None and value == getattr(reference, f.name):
            continue
        if value is not None:  # TOML has no null: an absent key is the None default
            lines.append(f"{f.name} = {_toml_value(value)}")
    return [*lines, ""] if len(lines) > 1 or reference is None else []


def dumps_scenario(scenario: Scenario, defaults: bool = True) -> str:
    """The scenario as TOML text that :func:`loads_scenario` reads back to an equal scenario
    (the area as points, polygons counter-clockwise).

    ``[vehicle]``, ``[sonar]`` and ``[nav]`` hold only what differs from the scenario's profile
    (named at the top unless ``ideal``), so that the file flown with ``--profile realistic`` (a
    generated world, say) takes that profile's values for everything it does not set itself.
    ``[coverage]`` is written out in full, or with ``defaults=False`` only where it differs from
    the defaults.
    """
    lines = [f"name = {_toml_value(scenario.name)}"]
    if scenario.seed is not None:
        lines.append(f"seed = {scenario.seed}")
    if scenario.profile != profiles.IDEAL:
        lines.append(f"profile = {_toml_value(scenario.profile)}")
    lines += ["", "[area]", f"points = {_toml_value(scenario.world.area)}", ""]
    lines += [
        "[start]",
        f"x_m = {_toml_value(scenario.start_x_m)}",
        f"y_m = {_toml_value(scenario.start_y_m)}",
        f"heading_deg = {_toml_value(scenario.start_heading_deg)}",
        "",
    ]
    if scenario.target is not None:
        tx, ty = scenario.target
        lines += ["[target]", f"x_m = {_toml_value(tx)}", f"y_m = {_toml_value(ty)}", ""]
    lines += _toml_table("coverage", scenario.coverage, None if defaults else CoverageConfig())
    tables = profiles.profile_tables(scenario.profile)
    lines += _toml_table(
        "vehicle", scenario.vehicle, build(VehicleConfig, tables["vehicle"], "profile")
    )
    lines += _toml_table("sonar", scenario.sonar, build(SonarConfig, tables["sonar"], "profile"))
    lines += _toml_table("nav", scenario.nav, build(NavConfig, tables["nav"], "profile"))
    obstacles = scenario.world.obstacles
    for obstacle in obstacles[: len(obstacles) - len(scenario.nogo)]:
        lines.append("[[obstacles]]")
        if isinstance(obstacle, CircleObstacle):
            lines += [
                'type = "circle"',
                f"center = {_toml_value(obstacle.center)}",
                f"radius_m = {_toml_value(obstacle.radius_m)}",
            ]
        else:
            lines += ['type = "polygon"', f"points = {_toml_value(obstacle.points)}"]
        lines.append("")
    for zone in scenario.nogo:
        lines += ["[[nogo]]", f"name = {_toml_value(zone.name)}"]
        lines += [f"polygon = {_toml_value(zone.polygon)}", ""]
    return "\n".join(lines)
