"""Each load client's world (pure): the vehicle hovers at the origin heading north towards a
waypoint 20 m north, with one round obstacle of its own across its bow.

Even clients have the obstacle on the left (west of the track), odd clients on the right, each at
its own offset and distance (:func:`obstacle`), so every answer must turn away from that client's
own obstacle, and a session that saw another client's sweeps would turn the wrong way. The
geometry and the HELLO and DECIDE are the latency payload's (:mod:`bench.payload`, Table 1).
"""

from __future__ import annotations

from dataclasses import dataclass

from bench.payload import MAX_RANGE_M, decide, hello
from protocol import Decide, Hello, Ranges, float32_array, no_echo_m
from sim.geometry import bearing_vector, ray_circle


@dataclass(frozen=True)
class Obstacle:
    """A round obstacle, centre (x east, y north) and radius in metres."""

    x_m: float
    y_m: float
    radius_m: float


def obstacle(index: int) -> Obstacle:
    """Client ``index``'s obstacle: even on the left (west), odd on the right (east) of the
    track x = 0, overlapping it, 7 to 8.5 m ahead (past the 5 m danger range of Table 1, inside
    the 15 m detection range), each pair a little further out and further ahead."""
    side = -1.0 if index % 2 == 0 else 1.0
    pair = index // 2
    return Obstacle(side * (1.2 + 0.2 * (pair % 4)), 7.0 + 0.5 * (pair % 4), 2.0)


def turns_right(index: int) -> bool:
    """True when client ``index`` must turn right (its obstacle is on the left)."""
    return index % 2 == 0


def sweep_ranges_m(ob: Obstacle, bearings_deg: list[float]) -> list[float]:
    """Sonar model: range in metres from the origin along each bearing to ``ob``, or no echo
    (max + 1) beyond the 15 m detection range."""
    out = []
    for bearing in bearings_deg:
        east, north = bearing_vector(bearing)
        range_m = ray_circle(0.0, 0.0, east, north, ob.x_m, ob.y_m, ob.radius_m)
        out.append(range_m if range_m <= MAX_RANGE_M else no_echo_m(MAX_RANGE_M))
    return out


@dataclass(frozen=True)
class ClientWorld:
    """What client ``index`` sends every cycle: its sweep and its DECIDE pose and target."""

    index: int
    bearings_deg: tuple[float, ...]
    ranges_m: tuple[float, ...]

    def hello(self, seq: int) -> Hello:
        return hello(seq, 0, f"load-{self.index}")

    def ranges(self, seq: int) -> Ranges:
        return Ranges(
            seq,
            0,
            0.0,
            0.0,
            0.0,
            MAX_RANGE_M,
            float32_array(self.bearings_deg),
            float32_array(self.ranges_m),
        )

    def decide(self, seq: int) -> Decide:
        return decide(seq, 0)


def world(index: int) -> ClientWorld:
    """Client ``index``'s sweep: bearings 0..359 deg against its own obstacle."""
    bearings = [float(b) for b in range(360)]
    return ClientWorld(index, tuple(bearings), tuple(sweep_ranges_m(obstacle(index), bearings)))
