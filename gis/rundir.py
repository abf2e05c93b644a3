"""A run directory read back in local metres, with the datum that places it on the Earth.

What a run leaves (``auh-sil run``; a HIL or vehicle run leaves the same B1 telemetry):
``mission.toml`` (the mission file flown, with its datum; :mod:`sim.missionrun` copies it),
``scenario.toml`` (the scenario as flown), B1's ``trajectory.csv``, ``decisions.csv``,
``histograms.jsonl`` and ``mission.json`` (the planned waypoints, the attempted ones), the
simulator's ``pings.csv`` (each reading with B1's pose) and the two logs ``b1.log``/``b2.log``.
Only the trajectory and ``mission.json`` are required; the rest is exported when present.

Without a datum (a scenario in local metres) the run cannot be placed: :func:`load_run_dir`
says so, unless an origin is given, which becomes a local tangent plane datum at (0, 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from shapely import LineString, MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from controller_b1.missionfile import Datum, load_mission_file
from gis.area import GisError, LonLat
from protocol.tomlconf import ConfigError
from sim.backend import PING_COLUMNS
from sim.records import (
    Decisions,
    ReportError,
    Trajectory,
    read_decisions,
    read_histograms,
    read_json,
    read_trajectory,
)
from sim.scenario import load_scenario
from sim.world import CircleObstacle

Point = tuple[float, float]

UNCOVERED_MIN_M2 = 1.0
"""Uncovered pieces smaller than this are dropped: raster and buffer slivers along the edges."""


@dataclass(frozen=True)
class Echo:
    """One sonar reading: when, from where (B1's pose), along which bearing, how far (None: no
    echo within the maximum range)."""

    t_s: float
    x_m: float
    y_m: float
    heading_deg: float
    bearing_deg: float
    range_m: float | None

    @property
    def point(self) -> Point | None:
        """The echo's position, metres, or None without an echo."""
        if self.range_m is None:
            return None
        b = math.radians(self.bearing_deg)
        return (self.x_m + self.range_m * math.sin(b), self.y_m + self.range_m * math.cos(b))


@dataclass(frozen=True)
class RunGeometry:
    """A run in local metres (x east, y north of the datum's origin)."""

    directory: Path
    name: str
    datum: Datum | None
    """None only when read with ``need_datum=False`` from a run without one (MCAP needs none)."""
    area: tuple[Point, ...]
    swath_m: float
    nogo: tuple[tuple[str, tuple[Point, ...]], ...]
    obstacles: tuple[tuple[Point, ...], ...]
    """The simulated world's other obstacles (not known to B1), as polygons; empty for a real
    run."""
    waypoints: tuple[Point, ...]
    attempted: tuple[Point, ...]
    trajectory: Trajectory
    decisions: Decisions | None
    histograms: list[dict[str, Any]] = field(default_factory=list)
    pings: tuple[Echo, ...] = ()
    logs: dict[str, list[str]] = field(default_factory=dict)

    @property
    def track(self) -> list[Point]:
        return list(zip(self.trajectory.x_m.tolist(), self.trajectory.y_m.tolist(), strict=True))

    def echo_points(self) -> list[Point]:
        return [p for p in (echo.point for echo in self.pings) if p is not None]

    @cached_property
    def uncovered(self) -> list[Polygon]:
        """The free area (the area minus the no-go zones) minus the track (simplified to 5 cm)
        buffered by the swath w, as polygons of at least :data:`UNCOVERED_MIN_M2`."""
        free = Polygon(self.area)
        for _, zone in self.nogo:
            free = free.difference(Polygon(zone))
        track = self.track
        if len(track) >= 2:
            line = LineString(track).simplify(0.05)
            free = free.difference(line.buffer(self.swath_m))
        parts = free.geoms if isinstance(free, MultiPolygon) else [free]
        return [
            orient(p, 1.0)
            for p in parts
            if isinstance(p, Polygon) and not p.is_empty and p.area >= UNCOVERED_MIN_M2
        ]


def _circle_polygon(obstacle: CircleObstacle, sides: int = 32) -> tuple[Point, ...]:
    (cx, cy), r = obstacle.center, obstacle.radius_m
    return tuple(
        (cx + r * math.cos(2 * math.pi * k / sides), cy + r * math.sin(2 * math.pi * k / sides))
        for k in range(sides)
    )


def read_pings(path: Path) -> tuple[Echo, ...]:
    """``pings.csv`` (see :mod:`sim.backend`), naming the file and line of anything wrong."""
    lines = path.read_text(encoding="utf-8").splitlines()
    if not lines or tuple(lines[0].split(",")) != PING_COLUMNS:
        raise GisError(f"{path}: expected the header {','.join(PING_COLUMNS)}")
    out = []
    for number, line in enumerate(lines[1:], start=2):
        try:
            t, x, y, h, b, r = line.split(",")
            out.append(
                Echo(
                    float(t), float(x), float(y), float(h), float(b), None if r == "" else float(r)
                )
            )
        except ValueError:
            raise GisError(f"{path}:{number}: not a ping row: {line!r}") from None
    return tuple(out)


def _datum(directory: Path, origin: LonLat | None, need: bool) -> tuple[Datum | None, Any]:
    mission_path = directory / "mission.toml"
    mission = None
    if mission_path.exists():
        try:
            mission = load_mission_file(mission_path)
        except ConfigError as exc:
            raise GisError(str(exc)) from None
    if origin is not None:
        return Datum(lat_deg=origin[1], lon_deg=origin[0]), mission
    if (mission is None or mission.datum is None) and not need:
        return None, mission
    if mission is None or mission.datum is None:
        what = "no mission.toml" if mission is None else "mission.toml has no [datum]"
        raise GisError(
            f"{directory}: no datum ({what}: the run was flown in local metres only); give "
            "--origin LAT,LON to place its (0, 0)"
        )
    return mission.datum, mission


def load_run_dir(
    directory: Path, origin: LonLat | None = None, need_datum: bool = True
) -> RunGeometry:
    """Read a run directory (see the module docstring). Raises GisError naming the file."""
    if not (directory / "trajectory.csv").exists():
        raise GisError(f"{directory}: not a run directory (no trajectory.csv)")
    datum, mission = _datum(directory, origin, need_datum)
    try:
        record = read_json(directory / "mission.json")
        trajectory = read_trajectory(directory / "trajectory.csv")
        decisions = (
            read_decisions(directory / "decisions.csv")
            if (directory / "decisions.csv").exists()
            else None
        )
        histograms = (
            read_histograms(directory / "histograms.jsonl")
            if (directory / "histograms.jsonl").exists()
            else []
        )
        scenario = (
            load_scenario(directory / "scenario.toml")
            if (directory / "scenario.toml").exists()
            else None
        )
    except (ReportError, ConfigError) as exc:
        raise GisError(str(exc)) from None
    if mission is not None:
        name, area, swath = mission.spec.name, mission.spec.area_points, mission.spec.swath_m
        nogo = tuple((z.name, z.polygon) for z in mission.nogo)
    elif scenario is not None:
        name, area, swath = scenario.name, scenario.world.area, scenario.coverage.swath_m
        nogo = tuple((z.name, z.polygon) for z in scenario.nogo)
    else:
        raise GisError(f"{directory}: neither mission.toml nor scenario.toml: no area to export")
    obstacles: list[tuple[Point, ...]] = []
    if scenario is not None:
        unknown = scenario.world.obstacles[: len(scenario.world.obstacles) - len(scenario.nogo)]
        for obstacle in unknown:
            if isinstance(obstacle, CircleObstacle):
                obstacles.append(_circle_polygon(obstacle))
            else:
                obstacles.append(tuple(obstacle.points))
    logs = {}
    for board in ("b1", "b2"):
        path = directory / f"{board}.log"
        if path.exists():
            logs[board] = path.read_text(encoding="utf-8", errors="replace").splitlines()
    pings_path = directory / "pings.csv"
    return RunGeometry(
        directory=directory,
        name=name,
        datum=datum,
        area=tuple(area),
        swath_m=swath,
        nogo=nogo,
        obstacles=tuple(obstacles),
        waypoints=tuple(tuple(p) for p in record.get("waypoints", [])),
        attempted=tuple(tuple(p) for p in record.get("attempted_waypoints", [])),
        trajectory=trajectory,
        decisions=decisions,
        histograms=histograms,
        pings=read_pings(pings_path) if pings_path.exists() else (),
        logs=logs,
    )
