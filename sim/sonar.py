"""The single-beam echo sounder (paper section 2.3 and Algorithm 1's
CalIntersectionPoint).

One ping casts a beam from the transducer (the vehicle's centre, or a mount offset) along the
vehicle's heading plus a mount angle, and reports the distance to the nearest obstacle edge or
circle (and the area's edge, if configured), or "no echo" within the maximum range. Two stages:

1. the geometry, pure: the first return of the beam. A beam of width 0 is one exact ray (the
   paper's model). A wider one is, with ``beam_model = "cone"``, the exact cone: the nearest
   obstacle point anywhere inside the beam's wedge (:class:`ConeGeometry`; the nearest point of a
   set seen from a point is never hidden behind something nearer, so no occlusion test is
   needed); with ``beam_model = "rays"``, ``beam_rays`` rays spread evenly across it, the nearest
   echo winning (:func:`beam_range_m`), which misses a corner that lies between two rays;
2. :func:`corrupt`: what the instrument makes of it, from uniform and normal draws the caller
   passes in: dropout (no reading at all), Gaussian range noise on true echoes, clipped to
   [0, max], the blanking (a first return nearer than ``min_range_m`` is not reported: the
   transducer is still ringing from its own pulse, and the echo that falls there hides what is
   behind it), a spurious echo (a fish, bubbles: a false return at a uniform range in (0, max];
   the first return wins, so it shows only when nearer than the true echo and beyond the
   blanking).

:class:`SimSonar` is the shell: it owns the seeded random streams and the ping timing. A ping
costs ``ping_period_s`` of simulated time: asking again sooner makes the sounder wait for the
backend clock to reach the next ping slot, as a blocking driver would.

Time of flight (``time_of_flight``): sound goes out and back at ``sound_speed_mps``, so the
driver's call returns 2 r / c after the pulse left (r the reported range; the whole listening
window 2 max / c when nothing came back). We take "latency" as a blocking driver shows it: the
range is the one at the emission (the geometry is cast from the true pose when the pulse leaves;
the vehicle moves under 2 cm in the 20 ms that 15 m costs), the Ping is stamped with the emission
time, and the backend's clock runs on by 2 r / c before the call returns, the vehicle moving
meanwhile. B1 pairs the range with the pose it read just before the call, which is the pose at
emission; what the delay costs it is that time has passed when it acts on it.

Bearings: the geometry looks along the true heading at the ping (the world is real); the Ping
reports the bearing in the vehicle's navigation frame (its estimated heading plus the mount angle,
what B1 would compute from its own heading), when the backend gives an estimate.

Defaults model the paper's sensor, an exact ray with a 15 m range (Table 1), and add no
imperfection; the ``realistic`` profile (:mod:`sim.profiles`) switches on a real unit's beam,
noise, dropouts, spurious echoes, blanking and time of flight.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from controller_b1.drivers import Ping
from controller_b1.geo import bearing_vector, signed_diff_deg, wrap_deg
from controller_b1.planar import Edge, Point, edges_of, point_in_polygon
from protocol.tomlconf import field
from sim.geometry import bounding_circle, ray_circle
from sim.streams import Draws
from sim.vehicle import SimVehicle
from sim.world import CircleObstacle, World


@dataclass(frozen=True)
class SonarConfig:
    """The ``[sonar]`` table of a scenario."""

    max_range_m: float = field(15.0, min=0.0, min_exclusive=True, max=200.0)
    """Table 1 "detection range" 15 m: nothing further is reported (no echo)."""
    ping_period_s: float = field(0.1, min=0.001, max=10.0)
    """Our choice, 10 pings per second: sound needs 20 ms for 15 m and back (1500 m/s), and
    single-beam sounders of this range ping at 10 to 20 Hz. A 29-direction sweep (Table 1
    "detection number" 15 per side) then costs about 3 s."""
    beam_width_deg: float = field(0.0, min=0.0, max=90.0)
    """Full beam width; 0 = one exact ray, the paper's model (its intersection computation)."""
    beam_rays: int = field(5, min=1, max=181)
    """Rays spread across a beam of non-zero width (the nearest echo wins), ``rays`` model."""
    beam_model: str = field("rays", choices=("rays", "cone"))
    """How a beam of non-zero width is cast: ``cone``, the exact nearest return inside the beam;
    ``rays``, ``beam_rays`` rays across it (kept so that files written for it fly the same)."""
    min_range_m: float = field(0.0, min=0.0, max=10.0)
    """Blanking: a first return nearer than this is not reported; 0 as in the paper."""
    time_of_flight: bool = False
    """Whether a ping's call returns 2 r / c after its emission (the clock runs on meanwhile);
    off as in the paper."""
    sound_speed_mps: float = field(1500.0, min=1300.0, max=1800.0)
    """c for the time of flight: 1500 m/s, the usual round figure for seawater (about 1450 to
    1550 m/s with temperature, salinity and depth; fresh water about 1480)."""
    range_noise_sd_m: float = field(0.0, min=0.0, max=10.0)
    """Standard deviation of Gaussian noise on true echoes; 0 as in the paper."""
    dropout_prob: float = field(0.0, min=0.0, max=1.0)
    """Probability that a ping gives no reading at all; 0 as in the paper."""
    spurious_prob: float = field(0.0, min=0.0, max=1.0)
    """Probability of a false echo at a uniform range in (0, max_range_m]; 0 as in the paper."""
    fault_prob: float = field(0.0, min=0.0, max=1.0)
    """Probability that the driver reports garbage instead of a reading (NaN, a negative, an
    infinite or a beyond-maximum range, in turn): a faulty sounder, to exercise B1's refusal of
    bad readings. 0 by default."""
    boundary_echo: bool = False
    """Whether the area's edge echoes like a wall. Off: real survey areas have no walls."""
    mount_bearing_deg: float = field(0.0, min=-180.0, max=180.0)
    """The beam's angle from the heading, clockwise (the paper's sounder looks straight ahead)."""
    mount_forward_m: float = field(0.0, min=-10.0, max=10.0)
    """Transducer position ahead of the vehicle's centre (0: the centre, as in the paper)."""
    mount_starboard_m: float = field(0.0, min=-10.0, max=10.0)
    """Transducer position to starboard of the vehicle's centre."""


def beam_offsets_deg(config: SonarConfig) -> tuple[float, ...]:
    """The rays' angles from the beam axis: 0 alone for a thin beam, else ``beam_rays`` evenly
    from -width/2 to +width/2."""
    if config.beam_width_deg == 0.0 or config.beam_rays == 1:
        return (0.0,)
    half = 0.5 * config.beam_width_deg
    n = config.beam_rays
    return tuple(-half + i * config.beam_width_deg / (n - 1) for i in range(n))


def beam_range_m(
    world: World,
    x_m: float,
    y_m: float,
    bearing_deg: float,
    offsets_deg: Sequence[float],
    max_range_m: float,
    boundary: bool,
) -> float | None:
    """Stage 1, the geometry: the nearest echo in metres over the beam's rays from (x_m, y_m)
    around world bearing ``bearing_deg``, or None if none lies within ``max_range_m``."""
    best = math.inf
    for offset in offsets_deg:
        dx, dy = bearing_vector(bearing_deg + offset)
        hit = world.ray_along_m(x_m, y_m, dx, dy, max_range_m, boundary)
        if hit < best:
            best = hit
    return None if best > max_range_m else best


class ConeGeometry:
    """The exact cone: the nearest point of any obstacle (and, with ``boundary``, of the area's
    edge) inside a beam's wedge, from the world's obstacles, precomputed once.

    A polygon's edge is clipped to the wedge (two half-planes through the apex: the wedge is
    under 180 deg wide) and its nearest point to the apex taken; a circle's nearest point is the
    one towards its centre when that direction lies in the wedge, else on one of the wedge's two
    border rays. An apex inside an obstacle gives 0.
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self._circles: list[tuple[float, float, float]] = []
        self._polygons: list[tuple[float, float, float, tuple[Point, ...], tuple[Edge, ...]]] = []
        for obstacle in world.obstacles:
            if isinstance(obstacle, CircleObstacle):
                cx, cy = obstacle.center
                self._circles.append((cx, cy, obstacle.radius_m))
            else:
                cx, cy, r = bounding_circle(obstacle.points)
                self._polygons.append((cx, cy, r, obstacle.points, edges_of(obstacle.points)))
        self._area_edges = edges_of(world.area)

    def nearest_m(
        self,
        x_m: float,
        y_m: float,
        bearing_deg: float,
        width_deg: float,
        max_range_m: float,
        boundary: bool,
    ) -> float | None:
        """The first return in metres of a beam of full width ``width_deg`` (0 to 179) from
        (x_m, y_m) about world bearing ``bearing_deg``, or None if none lies within
        ``max_range_m``."""
        half = 0.5 * width_deg
        lx, ly = bearing_vector(bearing_deg - half)
        rx, ry = bearing_vector(bearing_deg + half)
        best = math.inf
        for cx, cy, r in self._circles:
            wx, wy = cx - x_m, cy - y_m
            d = math.hypot(wx, wy)
            if d <= r:
                return 0.0
            if d - r >= best:
                continue
            centre_bearing = math.degrees(math.atan2(wx, wy))
            if abs(signed_diff_deg(centre_bearing, bearing_deg)) <= half:
                best = d - r
            else:
                best = min(
                    best,
                    ray_circle(x_m, y_m, lx, ly, cx, cy, r),
                    ray_circle(x_m, y_m, rx, ry, cx, cy, r),
                )
        for cx, cy, r, points, edges in self._polygons:
            d = math.hypot(cx - x_m, cy - y_m)
            if d <= r and point_in_polygon(x_m, y_m, points):
                return 0.0
            if d - r >= min(best, max_range_m):
                continue
            for edge in edges:
                best = min(best, _wedge_segment(x_m, y_m, lx, ly, rx, ry, edge))
        if boundary:
            for edge in self._area_edges:
                best = min(best, _wedge_segment(x_m, y_m, lx, ly, rx, ry, edge))
        return None if best > max_range_m else best


def _wedge_segment(
    ox: float, oy: float, lx: float, ly: float, rx: float, ry: float, edge: Edge
) -> float:
    """Distance from the apex (ox, oy) to the nearest point of ``edge`` inside the wedge between
    the border directions (lx, ly) (anticlockwise side) and (rx, ry); inf if none is inside."""
    ax, ay, bx, by = edge[0] - ox, edge[1] - oy, edge[2] - ox, edge[3] - oy
    t0, t1 = 0.0, 1.0
    # Inside: clockwise of the left border (lx*y - ly*x <= 0) and anticlockwise of the right one.
    for fa, fb in ((ly * ax - lx * ay, ly * bx - lx * by), (rx * ay - ry * ax, rx * by - ry * bx)):
        if fa < 0.0 and fb < 0.0:
            return math.inf
        if fa < 0.0:
            t0 = max(t0, fa / (fa - fb))
        elif fb < 0.0:
            t1 = min(t1, fa / (fa - fb))
    if t0 > t1:
        return math.inf
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    t = t0 if length2 == 0.0 else min(max(-(ax * dx + ay * dy) / length2, t0), t1)
    return math.hypot(ax + t * dx, ay + t * dy)


def corrupt(
    true_range_m: float | None,
    u_dropout: float,
    u_spurious: float,
    u_spurious_range: float,
    noise: float,
    config: SonarConfig,
) -> tuple[bool, float | None]:
    """Stage 2, the instrument: ``(dropped, range_m)`` from a true range and one draw of each
    kind (``u_*`` uniform in [0, 1), ``noise`` standard normal). ``dropped`` means no reading;
    ``range_m`` None means no echo within ``config.max_range_m`` (or none beyond the blanking)."""
    if u_dropout < config.dropout_prob:
        return True, None
    max_range = config.max_range_m
    reading = true_range_m
    if reading is not None and config.range_noise_sd_m > 0.0:
        reading = min(max(reading + config.range_noise_sd_m * noise, 0.0), max_range)
    if reading is not None and reading < config.min_range_m:
        reading = None
    if u_spurious < config.spurious_prob:
        false_echo = max_range * (1.0 - u_spurious_range)
        if (reading is None or false_echo < reading) and false_echo >= config.min_range_m:
            reading = false_echo
    return False, reading


_GARBAGE = (math.nan, -0.01, math.inf, 2.0)
"""Faulty readings, as multiples of the maximum range: NaN, negative, infinite, beyond."""


class SimSonar:
    """The simulated echo sounder, implementing ``controller_b1.drivers.EchoSounder``.

    ``clock()`` gives the backend's time; ``wait_until(t_s)`` lets the backend run until then;
    ``listen(dt_s)`` lets ``dt_s`` more pass (the time of flight); ``heading_estimate()`` gives the
    vehicle's estimated heading for the bearing the Ping reports (absent: the true heading).
    Dropout, spurious echoes and noise each draw from their own stream of ``seed`` (one draw per
    ping while enabled; a stream that is off for the run is not drawn, as no draw of it could
    change a reading), so switching one on leaves the others' pattern unchanged.
    """

    def __init__(
        self,
        world: World,
        vehicle: SimVehicle,
        config: SonarConfig,
        seed: int,
        clock: Callable[[], float],
        wait_until: Callable[[float], None],
        listen: Callable[[float], None] | None = None,
        heading_estimate: Callable[[], float] | None = None,
    ) -> None:
        self.world = world
        self.config = config
        self.max_range_m = config.max_range_m
        self.ping_period_s = config.ping_period_s
        self.beam_width_deg = config.beam_width_deg  # B1 tells B2 in its HELLO
        self.pings = 0
        self.dropouts = 0
        self._vehicle = vehicle
        self._clock = clock
        self._wait_until = wait_until
        self._listen = listen
        self._heading_estimate = heading_estimate
        if config.time_of_flight and listen is None:
            raise ValueError("sonar: time_of_flight needs a clock to run on (listen)")
        self._offsets = beam_offsets_deg(config)
        self._cone = (
            ConeGeometry(world)
            if config.beam_model == "cone" and config.beam_width_deg > 0.0
            else None
        )
        self._next_ping_s = -math.inf
        streams = np.random.SeedSequence(seed).spawn(5)
        self._dropout = Draws(np.random.default_rng(streams[0]), normal=False)
        self._spurious = Draws(np.random.default_rng(streams[1]), normal=False)
        self._spurious_range = Draws(np.random.default_rng(streams[2]), normal=False)
        self._noise = Draws(np.random.default_rng(streams[3]), normal=True)
        # A fifth stream, spawned after the first four, leaves their patterns unchanged.
        self._fault = Draws(np.random.default_rng(streams[4]), normal=False)
        self.faults = 0
        # A stream whose effect is off for the run cannot change a reading: it is not drawn
        # (the others' patterns do not depend on it). 1.0 never passes a probability test.
        self._draws = (
            config.dropout_prob > 0.0,
            config.spurious_prob > 0.0,
            config.range_noise_sd_m > 0.0,
            config.fault_prob > 0.0,
        )
        self.on_ping: Callable[[Ping], None] | None = None
        """Called with every Ping returned (the backend's ping record)."""

    def ping(self) -> Ping | None:
        """Fire one ping along the heading (plus the mount angle); None on a dropout."""
        if self._clock() < self._next_ping_s - 1e-9:
            self._wait_until(self._next_ping_s)
        t_s = self._clock()
        self._next_ping_s = t_s + self.ping_period_s
        k = self._vehicle.kinematics
        cfg = self.config
        x_m, y_m = k.x_m, k.y_m
        if cfg.mount_forward_m or cfg.mount_starboard_m:
            fx, fy = bearing_vector(k.heading_deg)
            x_m += cfg.mount_forward_m * fx + cfg.mount_starboard_m * fy
            y_m += cfg.mount_forward_m * fy - cfg.mount_starboard_m * fx
        bearing = wrap_deg(k.heading_deg + cfg.mount_bearing_deg)
        if self._cone is not None:
            true_range = self._cone.nearest_m(
                x_m, y_m, bearing, cfg.beam_width_deg, cfg.max_range_m, cfg.boundary_echo
            )
        else:
            true_range = beam_range_m(
                self.world, x_m, y_m, bearing, self._offsets, cfg.max_range_m, cfg.boundary_echo
            )
        if self._heading_estimate is not None:
            bearing = wrap_deg(self._heading_estimate() + cfg.mount_bearing_deg)
        dropout, spurious, noise, fault = self._draws
        dropped, reading = corrupt(
            true_range,
            self._dropout.next() if dropout else 1.0,
            self._spurious.next() if spurious else 1.0,
            self._spurious_range.next() if spurious else 1.0,
            self._noise.next() if noise else 0.0,
            cfg,
        )
        self.pings += 1
        if dropped:
            self.dropouts += 1
            self._fly(None)
            return None
        if fault and self._fault.next() < cfg.fault_prob:
            reading = _GARBAGE[self.faults % len(_GARBAGE)] * (cfg.max_range_m or 1.0)
            self.faults += 1
            self._fly(None)
        else:
            self._fly(reading)
        ping = Ping(t_s, bearing, reading)
        if self.on_ping is not None:
            self.on_ping(ping)
        return ping

    def _fly(self, range_m: float | None) -> None:
        """Let the time of flight pass: 2 r / c for an echo, the listening window for none."""
        if self.config.time_of_flight and self._listen is not None:
            r = self.config.max_range_m if range_m is None else range_m
            self._listen(2.0 * r / self.config.sound_speed_mps)
