"""The simulated echo sounder: geometry through the vehicle, imperfections, timing, determinism."""

from __future__ import annotations

import math
import statistics

import pytest

from controller_b1.drivers import Ping
from sim.backend import SimBackend
from sim.scenario import loads_scenario

SEED = 4242
PINGS = 10_000


def backend(
    sonar: str = "", obstacles: str = "", seed: int = SEED, heading: float = 0.0
) -> SimBackend:
    """A 100 m square world, the vehicle at (50, 50), with the given [sonar] lines and obstacles."""
    text = f"""
name = "sonar-test"
[area]
width_m = 100.0
height_m = 100.0
[start]
x_m = 50.0
y_m = 50.0
heading_deg = {heading}
[sonar]
{sonar}
{obstacles}
"""
    return SimBackend(loads_scenario(text, "sonar-test.toml"), seed=seed)


WALL_NORTH_10M = """
[[obstacles]]
type = "polygon"
points = [[30.0, 60.0], [70.0, 60.0], [70.0, 62.0], [30.0, 62.0]]
"""


def pings(sim: SimBackend, count: int) -> list[Ping | None]:
    out = []
    for _ in range(count):
        out.append(sim.sonar.ping())
        sim.advance(sim.sonar.ping_period_s)
    return out


def test_ping_fires_along_the_heading() -> None:
    """GIVEN a wall 10 m north and 10 m east of the vehicle's centre (an exact ray, defaults)
    WHEN it pings heading north, then turns on the spot to east and pings
    THEN each ping carries its bearing and the 10 m range; west has no echo (None)."""
    obstacles = (
        WALL_NORTH_10M
        + """
[[obstacles]]
type = "circle"
center = [62.0, 50.0]
radius_m = 2.0
"""
    )
    sim = backend(obstacles=obstacles)
    north = sim.sonar.ping()
    assert north == Ping(0.0, 0.0, pytest.approx(10.0, abs=1e-12))
    sim.vehicle.command(0.0, 90.0)
    sim.advance(4.0)
    east = sim.sonar.ping()
    assert east is not None and east.bearing_deg == 90.0
    assert east.range_m == pytest.approx(10.0, abs=1e-9)
    sim.vehicle.command(0.0, 270.0)
    sim.advance(8.0)
    west = sim.sonar.ping()
    assert west is not None and west.bearing_deg == 270.0 and west.range_m is None
    assert sim.sonar.max_range_m == 15.0


def test_range_noise_statistics() -> None:
    """GIVEN a wall 10 m ahead and range_noise_sd_m = 0.1
    WHEN 10k seeded pings are taken
    THEN the mean is 10 m within 0.005 m (5 standard errors) and the spread 0.1 within 3 %."""
    sim = backend("range_noise_sd_m = 0.1", WALL_NORTH_10M)
    ranges = [p.range_m for p in pings(sim, PINGS) if p is not None and p.range_m is not None]
    assert len(ranges) == PINGS
    assert statistics.fmean(ranges) == pytest.approx(10.0, abs=0.005)
    assert statistics.stdev(ranges) == pytest.approx(0.1, rel=0.03)


def test_noisy_ranges_stay_within_zero_and_max() -> None:
    """GIVEN a wall 14.9 m ahead and 0.5 m of noise
    WHEN 10k pings are taken
    THEN no reading exceeds the 15 m maximum and about 42 % are clipped to it."""
    obstacles = """
[[obstacles]]
type = "polygon"
points = [[30.0, 64.9], [70.0, 64.9], [70.0, 66.0], [30.0, 66.0]]
"""
    sim = backend("range_noise_sd_m = 0.5", obstacles)
    ranges = [p.range_m for p in pings(sim, PINGS) if p is not None]
    assert all(r is not None and 0.0 <= r <= 15.0 for r in ranges)
    clipped = sum(r == 15.0 for r in ranges) / len(ranges)
    expected = 0.5 * math.erfc((15.0 - 14.9) / 0.5 / math.sqrt(2.0))
    assert clipped == pytest.approx(expected, abs=0.015)


def test_dropout_statistics() -> None:
    """GIVEN dropout_prob = 0.2
    WHEN 10k seeded pings are taken
    THEN about 20 % (within 1.2 %, 3 standard errors) return None, and the sounder counts them."""
    sim = backend("dropout_prob = 0.2", WALL_NORTH_10M)
    results = pings(sim, PINGS)
    dropped = sum(p is None for p in results)
    assert dropped / PINGS == pytest.approx(0.2, abs=0.012)
    assert sim.sonar.dropouts == dropped
    assert sim.sonar.pings == PINGS
    assert all(p.range_m == pytest.approx(10.0) for p in results if p is not None)


def test_spurious_echo_statistics_in_open_water() -> None:
    """GIVEN no obstacles and spurious_prob = 0.1
    WHEN 10k seeded pings are taken
    THEN about 10 % report an echo, at ranges uniform over (0, 15] (mean 7.5 m)."""
    sim = backend("spurious_prob = 0.1")
    echoes = [p.range_m for p in pings(sim, PINGS) if p is not None and p.range_m is not None]
    assert len(echoes) / PINGS == pytest.approx(0.1, abs=0.009)
    assert all(0.0 < r <= 15.0 for r in echoes)
    assert statistics.fmean(echoes) == pytest.approx(7.5, abs=0.45)


def test_spurious_echo_shows_only_before_the_true_echo() -> None:
    """GIVEN a wall 10 m ahead and spurious_prob = 0.3
    WHEN 10k pings are taken
    THEN readings are the wall or nearer; the nearer ones are about 0.3 * 10/15 = 20 %."""
    sim = backend("spurious_prob = 0.3", WALL_NORTH_10M)
    ranges = [p.range_m for p in pings(sim, PINGS) if p is not None]
    assert all(r is not None and r <= 10.0 + 1e-9 for r in ranges)
    nearer = sum(r < 10.0 - 1e-9 for r in ranges) / PINGS
    assert nearer == pytest.approx(0.2, abs=0.012)


def test_beam_width_sees_what_a_thin_ray_misses() -> None:
    """GIVEN a 0.4 m pole 10 m ahead and 0.5 m to the side (2.9 deg off the axis)
    WHEN the exact ray and a 10 deg beam of 5 rays ping it
    THEN the ray misses and the beam echoes from its 2.5 deg ray, at about 9.8 m."""
    pole = """
[[obstacles]]
type = "circle"
center = [50.5, 60.0]
radius_m = 0.2
"""
    assert backend(obstacles=pole).sonar.ping().range_m is None
    wide = backend("beam_width_deg = 10.0\nbeam_rays = 5", pole).sonar.ping()
    assert wide is not None and wide.bearing_deg == 0.0
    assert wide.range_m == pytest.approx(9.82, abs=0.02)


def test_mount_offsets() -> None:
    """GIVEN a wall 10 m north of the centre, or a 1 m pole 10 m north and 5 m east of it
    WHEN the transducer sits 1 m forward, looks 90 deg to starboard from a west heading, or sits
    5 m to starboard
    THEN the forward mount reads 9 m; the side-looking one pings bearing 0 and reads 10 m; the
    starboard mount sees the pole at 9.5 m, which the centred one misses."""
    forward = backend("mount_forward_m = 1.0", WALL_NORTH_10M).sonar.ping()
    assert forward.range_m == pytest.approx(9.0)
    side = backend("mount_bearing_deg = 90.0", WALL_NORTH_10M, heading=270.0).sonar.ping()
    assert side is not None and side.bearing_deg == 0.0
    assert side.range_m == pytest.approx(10.0)
    pole = """
[[obstacles]]
type = "circle"
center = [55.0, 60.0]
radius_m = 0.5
"""
    assert backend(obstacles=pole).sonar.ping().range_m is None
    assert backend("mount_starboard_m = 5.0", pole).sonar.ping().range_m == pytest.approx(9.5)


def test_a_ping_costs_its_period() -> None:
    """GIVEN the default 0.1 s ping period
    WHEN B1 pings twice without advancing the clock
    THEN the second ping waits for its slot: it is stamped 0.1 s and the clock has moved on;
    a ping after advance(0.1) does not wait."""
    sim = backend(obstacles=WALL_NORTH_10M)
    assert sim.sonar.ping_period_s == 0.1
    first, second = sim.sonar.ping(), sim.sonar.ping()
    assert first.t_s == 0.0
    assert second.t_s == pytest.approx(0.1) and sim.now_s() == pytest.approx(0.1)
    sim.advance(0.1)
    third = sim.sonar.ping()
    assert third.t_s == pytest.approx(0.2) and sim.now_s() == pytest.approx(0.2)
    sim.advance(0.1)
    assert sim.now_s() == pytest.approx(0.3)


def test_same_seed_same_pings() -> None:
    """GIVEN noise, dropout and spurious echoes all on
    WHEN two sounders with the same seed ping 2000 times while the vehicle turns
    THEN their pings are identical to the bit; a different seed gives different ones."""
    settings = "range_noise_sd_m = 0.05\ndropout_prob = 0.1\nspurious_prob = 0.05"

    def run(seed: int) -> list[Ping | None]:
        sim = backend(settings, WALL_NORTH_10M, seed=seed)
        out = []
        for i in range(2000):
            sim.vehicle.command(0.0, (i * 7.0) % 360.0)
            out.append(sim.sonar.ping())
            sim.advance(0.1)
        return out

    first, again, other = run(SEED), run(SEED), run(SEED + 1)
    assert first == again
    assert first != other


def test_enabling_noise_keeps_the_dropout_pattern() -> None:
    """GIVEN the same seed with dropout alone, then dropout plus noise and spurious echoes
    WHEN 2000 pings are taken
    THEN the same pings drop out (each effect draws from its own stream)."""

    def dropped(settings: str) -> list[bool]:
        return [p is None for p in pings(backend(settings, WALL_NORTH_10M), 2000)]

    alone = dropped("dropout_prob = 0.3")
    assert alone == dropped("dropout_prob = 0.3\nrange_noise_sd_m = 0.2\nspurious_prob = 0.2")
