"""The simulated echo sounder: geometry through the vehicle, imperfections, timing, determinism."""

from __future__ import annotations

import math
import random
import statistics

import pytest

from controller_b1.drivers import Ping
from sim.backend import SimBackend
from sim.scenario import load_scenario, loads_scenario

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


# A sharp corner (7 deg) pointing back at the sonar: its tip 8 m away at bearing 3 deg, inside a
# 10 deg beam, but its body lies wholly east of the beam's axis for the first 5 m.
_TX, _TY = 50.0 + 8.0 * math.sin(math.radians(3.0)), 50.0 + 8.0 * math.cos(math.radians(3.0))
CORNER = f"""
[[obstacles]]
type = "polygon"
points = [[{_TX}, {_TY}], [{_TX + 0.3}, {_TY + 5.0}], [{_TX - 0.3}, {_TY + 5.0}]]
"""


def test_a_cone_sees_a_corner_that_a_ray_at_the_same_bearing_misses() -> None:
    """GIVEN a sharp corner whose tip is 8 m away, 3 deg off the beam's axis
    WHEN a single ray, a 10 deg beam of 5 rays and the exact 10 deg cone ping it
    THEN the ray misses it; the rays see its flank late (over 0.4 m beyond the tip, their 2.5 deg
    spacing is 35 cm wide at 8 m); the cone echoes from the tip itself, at 8 m."""
    assert backend(obstacles=CORNER).sonar.ping().range_m is None
    rays = backend("beam_width_deg = 10.0", CORNER).sonar.ping().range_m
    cone = backend('beam_width_deg = 10.0\nbeam_model = "cone"', CORNER).sonar.ping()
    assert cone is not None and cone.bearing_deg == 0.0
    assert cone.range_m == pytest.approx(8.0, abs=1e-9)
    assert rays is not None and rays > 8.4
    narrow = backend('beam_width_deg = 5.0\nbeam_model = "cone"', CORNER).sonar.ping()
    assert narrow.range_m > 8.5  # the tip, 3 deg off, is outside a 5 deg beam: only the flank


def test_the_cone_is_the_limit_of_ever_denser_rays() -> None:
    """GIVEN paper-case2's two obstacles plus a circle, and 300 random poses and beam widths
    WHEN the exact cone and a fan of 2001 rays across the same beam ping from each
    THEN they agree within 2 cm (the fan's rays are 0.0005 to 0.015 deg apart) and the cone is
    never further: the fan only samples the wedge the cone covers whole."""
    from sim.sonar import ConeGeometry, beam_range_m
    from sim.world import CircleObstacle, World

    base = load_scenario("paper-case2").world
    world = World(base.area, (*base.obstacles, CircleObstacle((45.0, 10.0), 2.0)))
    cone = ConeGeometry(world)
    rng = random.Random(7)
    seen = 0
    for _ in range(300):
        x, y = rng.uniform(10.0, 60.0), rng.uniform(5.0, 45.0)
        bearing, width = rng.uniform(0.0, 360.0), rng.uniform(1.0, 30.0)
        offsets = [-width / 2 + width * i / 2000 for i in range(2001)]
        fan = beam_range_m(world, x, y, bearing, offsets, 15.0, False)
        exact = cone.nearest_m(x, y, bearing, width, 15.0, False)
        if fan is None:
            assert exact is None or exact > 14.98
            continue
        seen += 1
        assert exact is not None and exact <= fan + 1e-9
        assert fan - exact < 0.02, (x, y, bearing, width)
    assert seen > 40


def test_blanking_hides_a_return_nearer_than_the_minimum_range() -> None:
    """GIVEN a wall 0.4 m ahead of a transducer mounted 9.6 m forward (10 m from the centre)
    WHEN the sounder pings with 0.5 m of blanking, 0.3 m of it, and none
    THEN the 0.5 m blanking reports no echo, the others 0.4 m; and with a spurious echo on
    every ping (uniform in (0, 15] m), none nearer than the blanking is ever reported, and those
    between it and the wall show: (10 - 0.5) / 15 of the pings."""
    mount = "mount_forward_m = 9.6\n"
    assert backend(mount + "min_range_m = 0.5", WALL_NORTH_10M).sonar.ping().range_m is None
    near = backend(mount + "min_range_m = 0.3", WALL_NORTH_10M).sonar.ping()
    assert near.range_m == pytest.approx(0.4)
    assert backend(mount, WALL_NORTH_10M).sonar.ping().range_m == pytest.approx(0.4)
    noisy = backend("min_range_m = 0.5\nspurious_prob = 1.0", WALL_NORTH_10M)
    ranges = [p.range_m for p in pings(noisy, 2000) if p is not None]
    assert min(r for r in ranges if r is not None) >= 0.5
    shown = sum(r is not None and r < 10.0 - 1e-9 for r in ranges) / 2000
    assert shown == pytest.approx(9.5 / 15.0, abs=0.035)  # 3 binomial sd


def test_time_of_flight_adds_2r_over_c_and_stamps_the_emission() -> None:
    """GIVEN a wall 10 m ahead, sound at 1500 m/s, and 20 pings each followed by 0.1 s
    WHEN time of flight is on, then also with sound at 1300 m/s, then pinging open water
    THEN the clock ends 20 x 2 x 10 / 1500 s = 0.267 s later than without it (within one 20 ms
    step), 20 x 20 / 1300 = 0.308 s at 1300 m/s, and 20 x 2 x 15 / 1500 = 0.4 s with no echo (the
    whole listening window); each Ping is stamped when it left, the clock then being ahead."""

    def end_s(settings: str, obstacles: str = WALL_NORTH_10M) -> tuple[float, list[Ping | None]]:
        sim = backend(settings, obstacles)
        got = []
        for _ in range(20):
            before = sim.now_s()
            ping = sim.sonar.ping()
            assert ping is None or ping.t_s == before
            got.append(ping)
            sim.advance(0.1)
        return sim.now_s(), got

    plain, _ = end_s("")
    assert plain == pytest.approx(2.0)
    flown, got = end_s("time_of_flight = true")
    assert flown - plain == pytest.approx(20 * 2 * 10.0 / 1500.0, abs=0.02 + 1e-9)
    assert all(p is not None and p.range_m == pytest.approx(10.0) for p in got)
    slow, _ = end_s("time_of_flight = true\nsound_speed_mps = 1300.0")
    assert slow - plain == pytest.approx(20 * 20.0 / 1300.0, abs=0.02 + 1e-9)
    empty, _ = end_s("time_of_flight = true", obstacles="")
    assert empty - plain == pytest.approx(20 * 30.0 / 1500.0, abs=0.02 + 1e-9)


def test_a_ping_looks_along_the_true_heading_and_reports_the_estimated_one() -> None:
    """GIVEN a 0.5 m pole 10 m due north, a vehicle heading north whose navigation has a 2 deg
    heading bias, then a second-order autopilot turning the vehicle to 20 deg
    WHEN it pings
    THEN the geometry is the truth's (the pole, 9.5 m) and the bearing is the estimate's (2 deg);
    mid-turn the bearing is the heading at that instant, not the command."""
    pole = """
[[obstacles]]
type = "circle"
center = [50.0, 60.0]
radius_m = 0.5
"""
    text = f"""
name = "sonar-test"
[area]
width_m = 100.0
height_m = 100.0
[start]
x_m = 50.0
y_m = 50.0
heading_deg = 0.0
[vehicle]
heading_time_constant_s = 1.0
heading_overshoot_pct = 10.0
[nav]
heading_bias_deg = 2.0
{pole}
"""
    sim = SimBackend(loads_scenario(text, "sonar-test.toml"), seed=SEED)
    first = sim.sonar.ping()
    assert first.bearing_deg == pytest.approx(2.0) and first.range_m == pytest.approx(9.5)
    assert sim.vehicle.state().heading_deg == pytest.approx(2.0)
    sim.vehicle.command(0.0, 22.0)  # 20 deg true, in the estimated frame
    sim.advance(0.5)
    turning = sim.true_vehicle.kinematics.heading_deg
    assert 2.0 < turning < 18.0
    assert sim.sonar.ping().bearing_deg == pytest.approx(turning + 2.0)
