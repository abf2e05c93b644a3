"""The one payload every latency measurement sends: a 360-ping sweep near a wall, then DECIDE.

The vehicle hovers at the origin heading north with a straight wall 6 m ahead (the line
y = 6 m, beyond the paper's 5 m danger range and inside its 15 m detection range, Table 1). It has
pinged every bearing 0..359 deg: the beams that reach the wall within 15 m see it at
6 / cos(bearing) m, all others see no echo. The target waypoint is straight ahead through the
wall, so the decision must steer around it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controller_b1.link import HelloParams
from protocol import Decide, Hello, Ranges, encode, float32_array, no_echo_m

MAX_RANGE_M = 15.0
"""Sonar detection range, paper Table 1."""
WALL_AHEAD_M = 6.0
"""Distance to the wall straight ahead: just outside the 5 m danger range of Table 1."""
SPEED_MPS = 0.8
"""Cruise speed, paper Table 1."""
VEHICLE_RADIUS_M = 1.0
"""Half the 2 m diameter of Table 1."""
SAFETY_DISTANCE_M = 2.0
"""d_s of the enlargement r_rs = r_r + d_s: B1's default safety distance."""
MAX_YAW_RATE_DPS = 30.0
"""Yaw rate in the HELLO; the AUH turns on the spot, so it only shapes the masking circles."""
SECTORS = 360
"""alpha = 1 deg (the default sector count)."""
TARGET_AHEAD_M = 20.0
"""Target waypoint straight ahead, behind the wall."""


def hello_params(client: str) -> HelloParams:
    """The HELLO of a benchmark's B1 stand-in: the Table 1 vehicle above, named ``client``."""
    return HelloParams(
        vehicle_radius_m=VEHICLE_RADIUS_M,
        safety_distance_m=SAFETY_DISTANCE_M,
        sonar_max_range_m=MAX_RANGE_M,
        sectors=SECTORS,
        max_yaw_rate_dps=MAX_YAW_RATE_DPS,
        client=client,
    )


def wall_ranges_m(
    bearings_deg: list[float], wall_ahead_m: float, max_range_m: float
) -> list[float]:
    """Sonar model for a wall across the bow: range along each world bearing to the line
    y = ``wall_ahead_m`` from the origin, or no echo (max + 1) when it is beyond ``max_range_m``
    or behind. Bearings in degrees clockwise from north, ranges in metres."""
    no_echo = no_echo_m(max_range_m)
    out: list[float] = []
    for bearing in bearings_deg:
        north = math.cos(math.radians(bearing))
        range_m = wall_ahead_m / north if north > 0.0 else math.inf
        out.append(range_m if range_m <= max_range_m else no_echo)
    return out


def hello(seq: int, stamp_ns: int, client: str = "auh-bench") -> Hello:
    """The HELLO that opens the benchmark session (Table 1 geometry, 360 sectors)."""
    return Hello(
        seq=seq,
        stamp_ns=stamp_ns,
        client=client,
        vehicle_radius_m=VEHICLE_RADIUS_M,
        safety_distance_m=SAFETY_DISTANCE_M,
        sonar_max_range_m=MAX_RANGE_M,
        sectors=SECTORS,
        max_yaw_rate_dps=MAX_YAW_RATE_DPS,
    )


SWEEP_START_DEG = 0.0
SWEEP_STEP_DEG = 1.0
"""The sweep's bearings: 0..359 deg in 1 deg steps (Table 1's angle step), which RANGES carries
as this start and step (protocol v3)."""


def sweep_bearings_deg() -> list[float]:
    """The 360 bearings of the sweep, 0..359 deg."""
    return [SWEEP_START_DEG + i * SWEEP_STEP_DEG for i in range(360)]


def wall_sweep(seq: int, stamp_ns: int, *, as_array: bool = False) -> Ranges:
    """RANGES: 360 pings at bearings 0..359 deg from the origin, wall 6 m ahead, the bearings as
    a start and a step (``as_array``: as a float32 array, protocol v2's only form)."""
    bearings = sweep_bearings_deg()
    ranges = float32_array(wall_ranges_m(bearings, WALL_AHEAD_M, MAX_RANGE_M))
    if as_array:
        return Ranges(seq, stamp_ns, 0.0, 0.0, 0.0, MAX_RANGE_M, float32_array(bearings), ranges)
    return Ranges(
        seq=seq,
        stamp_ns=stamp_ns,
        x_m=0.0,
        y_m=0.0,
        heading_deg=0.0,
        max_range_m=MAX_RANGE_M,
        bearings_deg=float32_array(),
        ranges_m=ranges,
        bearing_start_deg=SWEEP_START_DEG,
        bearing_step_deg=SWEEP_STEP_DEG,
    )


def decide(seq: int, stamp_ns: int) -> Decide:
    """DECIDE: from the origin heading north, towards the target behind the wall."""
    return Decide(
        seq=seq,
        stamp_ns=stamp_ns,
        x_m=0.0,
        y_m=0.0,
        heading_deg=0.0,
        target_x_m=0.0,
        target_y_m=TARGET_AHEAD_M,
        speed_mps=SPEED_MPS,
    )


@dataclass(frozen=True)
class CycleFrames:
    """The two encoded frames of one control cycle, as they go on the wire."""

    ranges: bytes
    decide: bytes

    @property
    def size_bytes(self) -> int:
        """Bytes of both frames together (without any transport framing)."""
        return len(self.ranges) + len(self.decide)


def cycle_frames(seq: int = 1, stamp_ns: int = 0) -> CycleFrames:
    """RANGES (seq) and DECIDE (seq + 1) of one cycle, encoded with :func:`protocol.encode`."""
    return CycleFrames(
        ranges=encode(wall_sweep(seq, stamp_ns)), decide=encode(decide(seq + 1, stamp_ns))
    )
