"""The coverage plan's output: waypoints, lanes and the plan that holds them (paper Figs. 3b and
5b). World metres; headings clockwise from north in degrees."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, Literal

LANE_START: Final = "lane_start"
LANE_END: Final = "lane_end"
TRANSIT: Final = "transit"
TARGET: Final = "target"
WaypointKind = Literal["lane_start", "lane_end", "transit", "target"]


@dataclass(frozen=True)
class Waypoint:
    """One waypoint of a plan, world metres. ``kind`` is ``lane_start``, ``lane_end`` (the key
    points of paper Fig. 3b/5b), ``transit`` (a connecting move) or ``target`` (the end of a
    point-to-point leg)."""

    x_m: float
    y_m: float
    kind: WaypointKind


@dataclass(frozen=True)
class Lane:
    """One boustrophedon lane, in the direction it is flown, world metres. ``cell`` is the index
    of the decomposition cell it covers."""

    start_x_m: float
    start_y_m: float
    end_x_m: float
    end_y_m: float
    cell: int

    @property
    def length_m(self) -> float:
        """The lane's length in metres."""
        return math.hypot(self.end_x_m - self.start_x_m, self.end_y_m - self.start_y_m)


@dataclass(frozen=True)
class CoveragePlan:
    """A coverage plan: the waypoints in flying order, the lanes in flying order, the lane spacing
    w_t in metres, the lane heading in [0, 180) degrees and the number of cells."""

    waypoints: tuple[Waypoint, ...]
    lanes: tuple[Lane, ...]
    lane_spacing_m: float
    lane_heading_deg: float
    cell_count: int
