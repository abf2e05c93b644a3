"""A survey area as a reader finds it, in WGS84 degrees, before any projection or check."""

from __future__ import annotations

from dataclasses import dataclass

LonLat = tuple[float, float]
"""A WGS84 position: longitude then latitude, degrees (GeoJSON's and KML's order)."""

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
"""``auh-mission``'s exit codes: 2 for a bad input file or argument (nothing is written)."""


class GisError(ValueError):
    """A bad input: the message names the file, the feature and the problem."""


@dataclass(frozen=True)
class Zone:
    """A named ring of positions: the survey area or a no-go zone. ``ring`` is open (its first
    point is not repeated at the end)."""

    name: str
    ring: tuple[LonLat, ...]


@dataclass(frozen=True)
class SurveyArea:
    """What an input file says: the area, the known no-go zones, and where the vehicle may start:
    ``starts`` holds (what the file calls it, position) in order of preference (a plan's first
    waypoint, then its planned home); the first inside the free area is the start, and none at
    all leaves the choice to the import."""

    source: str
    name: str
    area: Zone
    nogo: tuple[Zone, ...] = ()
    starts: tuple[tuple[str, LonLat], ...] = ()


def open_ring(points: list[LonLat] | tuple[LonLat, ...]) -> tuple[LonLat, ...]:
    """The ring without its closing point (GeoJSON and KML repeat the first point at the end)."""
    ring = list(points)
    if len(ring) > 1 and ring[0] == ring[-1]:
        ring.pop()
    return tuple(ring)
