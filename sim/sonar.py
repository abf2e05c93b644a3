"""The single-beam echo sounder (paper section 2.3 and Algorithm 1's
CalIntersectionPoint).

One ping casts a beam from the transducer (the vehicle's centre, or a mount offset) along the
vehicle's heading plus a mount angle, and reports the distance to the nearest obstacle edge or
circle (and the area's edge, if configured), or "no echo" within the maximum range. Two stages:

1. :func:`beam_range_m`: the geometry, pure; a beam of width > 0 is cast as ``beam_rays`` rays
   spread evenly across it, and the nearest echo wins (as the first return of a real cone);
2. :func:`corrupt`: what the instrument makes of it, from uniform and normal draws the caller
   passes in: dropout (no reading at all), a spurious echo (a fish, bubbles: a false return at a
   uniform range in (0, max]; the first return wins, so it shows only when nearer than the true
   echo), Gaussian range noise on true echoes, clipped to [0, max].

:class:`SimSonar` is the shell: it owns the seeded random streams and the ping timing. A ping
costs ``ping_period_s`` of simulated time: asking again sooner makes the sounder wait for the
backend clock to reach the next ping slot, as a blocking driver would.

Defaults model the paper's sensor, an exact ray with a 15 m range (Table 1), and add no
imperfection; real single-beam units of this class have beams of 3 to 10 deg and centimetre noise,
which a scenario's ``[sonar]`` table can switch on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from controller_b1.drivers import Ping
from controller_b1.geo import bearing_vector, wrap_deg
from protocol.tomlconf import field
from sim.vehicle import SimVehicle
from sim.world import World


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
    """Rays spread across a beam of non-zero width (the nearest echo wins)."""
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
    ``range_m`` None means no echo within ``config.max_range_m``."""
    if u_dropout < config.dropout_prob:
        return True, None
    max_range = config.max_range_m
    reading = true_range_m
    if reading is not None and config.range_noise_sd_m > 0.0:
        reading = min(max(reading + config.range_noise_sd_m * noise, 0.0), max_range)
    if u_spurious < config.spurious_prob:
        false_echo = max_range * (1.0 - u_spurious_range)
        if reading is None or false_echo < reading:
            reading = false_echo
    return False, reading


_GARBAGE = (math.nan, -0.01, math.inf, 2.0)
"""Faulty readings, as multiples of the maximum range: NaN, negative, infinite, beyond."""


class _Draws:
    """One seeded stream of uniform or standard-normal floats, drawn from numpy in blocks (a
    scalar numpy call per ping would cost more than the ray casting)."""

    def __init__(self, rng: np.random.Generator, normal: bool, block: int = 4096) -> None:
        self._rng = rng
        self._normal = normal
        self._block = block
        self._values: list[float] = []
        self._index = 0

    def next(self) -> float:
        if self._index == len(self._values):
            draws = (
                self._rng.standard_normal(self._block)
                if self._normal
                else self._rng.random(self._block)
            )
            self._values = draws.tolist()
            self._index = 0
        value = self._values[self._index]
        self._index += 1
        return value


class SimSonar:
    """The simulated echo sounder, implementing ``controller_b1.drivers.EchoSounder``.

    ``clock()`` gives the backend's time; ``wait_until(t_s)`` lets the backend run until then.
    Dropout, spurious echoes and noise each draw from their own stream of ``seed`` (one draw per
    ping whether enabled or not), so switching one on leaves the others' pattern unchanged.
    """

    def __init__(
        self,
        world: World,
        vehicle: SimVehicle,
        config: SonarConfig,
        seed: int,
        clock: Callable[[], float],
        wait_until: Callable[[float], None],
    ) -> None:
        self.world = world
        self.config = config
        self.max_range_m = config.max_range_m
        self.ping_period_s = config.ping_period_s
        self.pings = 0
        self.dropouts = 0
        self._vehicle = vehicle
        self._clock = clock
        self._wait_until = wait_until
        self._offsets = beam_offsets_deg(config)
        self._next_ping_s = -math.inf
        streams = np.random.SeedSequence(seed).spawn(5)
        self._dropout = _Draws(np.random.default_rng(streams[0]), normal=False)
        self._spurious = _Draws(np.random.default_rng(streams[1]), normal=False)
        self._spurious_range = _Draws(np.random.default_rng(streams[2]), normal=False)
        self._noise = _Draws(np.random.default_rng(streams[3]), normal=True)
        # A fifth stream, spawned after the first four, leaves their patterns unchanged.
        self._fault = _Draws(np.random.default_rng(streams[4]), normal=False)
        self.faults = 0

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
        true_range = beam_range_m(
            self.world, x_m, y_m, bearing, self._offsets, cfg.max_range_m, cfg.boundary_echo
        )
        dropped, reading = corrupt(
            true_range,
            self._dropout.next(),
            self._spurious.next(),
            self._spurious_range.next(),
            self._noise.next(),
            cfg,
        )
        self.pings += 1
        if dropped:
            self.dropouts += 1
            return None
        if self._fault.next() < cfg.fault_prob:
            reading = _GARBAGE[self.faults % len(_GARBAGE)] * (cfg.max_range_m or 1.0)
            self.faults += 1
        return Ping(t_s, bearing, reading)
