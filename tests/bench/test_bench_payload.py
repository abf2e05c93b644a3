"""bench.payload: the RANGES(360) + DECIDE cycle every latency pair sends."""

from __future__ import annotations

import math

import protocol
from bench import payload


def test_wall_ranges_follow_the_secant_and_stop_at_max_range() -> None:
    """GIVEN a wall 6 m ahead and a 15 m sonar
    WHEN bearings 0, 60, 66, 67, 90, 180, 300 deg are pinged
    THEN 6, 12 and 6/cos(66) m hit the wall (60 deg west of north too); 67 deg is 15.4 m away,
    beyond range, so it and everything abeam or behind read no echo (16 m)."""
    out = payload.wall_ranges_m([0.0, 60.0, 66.0, 67.0, 90.0, 180.0, 300.0], 6.0, 15.0)
    assert out[0] == 6.0
    assert math.isclose(out[1], 12.0)
    assert math.isclose(out[2], 6.0 / math.cos(math.radians(66.0)))
    assert out[3:6] == [16.0, 16.0, 16.0]
    assert math.isclose(out[6], 12.0)


def test_cycle_frames_decode_to_a_full_sweep_and_a_decide_through_the_wall() -> None:
    """GIVEN the benchmark cycle
    WHEN both frames are decoded
    THEN RANGES has 360 pings at bearings 0..359 with 133 echoes (|bearing| <= 66 deg), and
    DECIDE asks for a target 20 m north from the origin at 0.8 m/s."""
    frames = payload.cycle_frames(seq=7, stamp_ns=11)
    ranges = protocol.decode(frames.ranges)
    decide = protocol.decode(frames.decide)
    assert isinstance(ranges, protocol.Ranges)
    assert isinstance(decide, protocol.Decide)
    assert ranges.fan and list(protocol.ranges_bearings(ranges)) == [float(b) for b in range(360)]
    echoes = [r for r in ranges.ranges_m if r <= ranges.max_range_m]
    assert len(echoes) == 133
    assert min(echoes) == 6.0
    assert (ranges.seq, decide.seq) == (7, 8)
    assert (decide.target_x_m, decide.target_y_m, decide.speed_mps) == (0.0, 20.0, 0.8)
    assert frames.size_bytes == len(frames.ranges) + len(frames.decide)
    assert len(frames.ranges) > 360 * 4
