"""Where in its beam an echo came from, narrowed down by the pings either side of it in a fan.
Pure, standard library only.

A cone's echo is the nearest return anywhere in its beam, so one ping alone can only place it on
the axis. Off the axis that is wrong by up to r sin(beta / 2) to the side (0.87 m at 10 m under
a 10 deg beam), and for the faces that matter most it is wrong into the water:

* a wall seen obliquely returns from the beam's edge nearest the wall's normal, so the axis
  point lies in front of the wall;
* a corner or a post returns at the same range to every beam that holds it, so a fan draws it
  as an arc across the water beside it.

B1's coverage map plans revisits through passages on such points, and a passage 7 m wide in
truth became narrower than the safe passing width 2 (r_r + d_s) = 6 m there: the region behind
it was reported ``narrow`` and never flown.

A fan's neighbours say more. A neighbour whose cone overlaps this one and met nothing as near
(its range longer by more than the noise, or no echo) shows the overlap clear at this range: the
echo came from the rest of the cone. Of what is left, a neighbour that met something nearer
points to the side the face comes from (a wall's normal): the echo came from that edge.
Otherwise it came from anywhere in what is left, and its middle is the best single guess. An
exact ray (no beam width) is left on its axis.

:class:`ArcPlacer` does that on a stream of pings: each echo is placed once its successor is
known, one ping late (a tenth of a second or so). B1's echo memory and its coverage map both take
the placed point, so that a revisit planned clear of the map's echoes is not then refused as
"against an obstacle" by the memory. What reacts at once keeps the ping itself: the danger range,
the leg-end test, and B2, which fuses every cone over its arc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

from controller_b1.geo import bearing_vector, signed_diff_deg

RANGE_TOL_M: Final = 0.15
"""How much longer a neighbour's range must be to show the overlap clear, and how much shorter
to point to a side: three times the realistic sounder's 5 cm noise."""
STATION_M: Final = 0.3
"""How far apart two pings may be taken and still be compared as one fan's: a hovering sweep
stays well within it, a vehicle under way moves 0.08 m between pings 0.1 s apart."""
GAP_S: Final = 2.0
"""How far apart in time two pings may be and still be neighbours: a fan pings every few tenths
of a second; a longer gap is a new fan or a turn between them."""


@dataclass(frozen=True)
class FanPing:
    """One ping as the placer needs it: where from, along which world bearing, and its range
    (None: no echo within the maximum range, which shows the whole cone clear)."""

    t_s: float
    x_m: float
    y_m: float
    bearing_deg: float
    range_m: float | None


def placed_bearing_deg(
    ping: FanPing, neighbours: tuple[FanPing, ...], beam_width_deg: float
) -> float:
    """The world bearing within ``ping``'s beam that its echo most likely came from, given the
    pings ``neighbours`` of the same fan (see the module docstring). The axis when the ping has
    no echo, the beam is an exact ray, or the neighbours contradict each other (noise)."""
    half = 0.5 * beam_width_deg
    if ping.range_m is None or half <= 0.0:
        return ping.bearing_deg
    lo, hi = -half, half
    nearer: list[float] = []
    for other in neighbours:
        offset = signed_diff_deg(other.bearing_deg, ping.bearing_deg)
        if not 1e-6 < abs(offset) < 2.0 * half:
            continue
        if other.range_m is None or other.range_m > ping.range_m + RANGE_TOL_M:
            # The other cone, offset - half .. offset + half, is clear at this range.
            if offset > 0.0:
                hi = min(hi, offset - half)
            else:
                lo = max(lo, offset + half)
        elif other.range_m < ping.range_m - RANGE_TOL_M:
            nearer.append(offset)
    if lo > hi:
        return ping.bearing_deg
    if len(nearer) == 1:
        return ping.bearing_deg + (hi if nearer[0] > 0.0 else lo)
    return ping.bearing_deg + 0.5 * (lo + hi)


def _same_fan(a: FanPing, b: FanPing) -> bool:
    return abs(b.t_s - a.t_s) <= GAP_S and math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) <= STATION_M


class ArcPlacer:
    """Places a stream of pings' echoes (:func:`placed_bearing_deg`), each once its successor is
    known. ``beam_width_deg``: the sounder's full beam width (0: an exact ray, placed on the
    axis at once)."""

    def __init__(self, beam_width_deg: float) -> None:
        if not beam_width_deg >= 0.0:
            raise ValueError(f"beam_width_deg: must be >= 0, got {beam_width_deg}")
        self.beam_width_deg = float(beam_width_deg)
        self._before: FanPing | None = None
        self._pending: FanPing | None = None

    def push(self, ping: FanPing) -> list[tuple[float, float]]:
        """Take the next ping; returns the echo points (x, y, world metres) placed now: the
        previous ping's, now that both its neighbours are known, or this one's at once for an
        exact ray."""
        if self.beam_width_deg <= 0.0:
            return [] if ping.range_m is None else [_point(ping, ping.bearing_deg)]
        placed = self._place_pending(ping)
        self._before, self._pending = self._pending, ping
        return placed

    def _place_pending(self, after: FanPing | None) -> list[tuple[float, float]]:
        ping = self._pending
        if ping is None or ping.range_m is None:
            return []
        neighbours = tuple(
            other for other in (self._before, after) if other is not None and _same_fan(ping, other)
        )
        return [_point(ping, placed_bearing_deg(ping, neighbours, self.beam_width_deg))]


def _point(ping: FanPing, bearing_deg: float) -> tuple[float, float]:
    assert ping.range_m is not None
    ux, uy = bearing_vector(bearing_deg)
    return ping.x_m + ping.range_m * ux, ping.y_m + ping.range_m * uy
