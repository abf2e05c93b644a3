"""controller_b1.echoes: confirmed echoes, and the queries guarded motion and the mission ask."""

from __future__ import annotations

import math
import random

import pytest

from controller_b1.echoes import EchoMap, refute_reach_m
from controller_b1.mission import MissionConfig


def test_one_echo_is_not_confirmed_and_a_second_from_the_same_place_is() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    assert not echoes.add(10.1, 10.1)
    assert not echoes.confirmed_within(10.0, 10.0, 5.0)
    assert echoes.add(10.4, 10.3)  # the next cell over: the same 3 x 3 block
    assert echoes.confirmed_within(10.0, 10.0, 5.0)


def test_echoes_far_apart_confirm_nothing() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    for k in range(20):
        echoes.add(3.0 * k, 0.0)  # 3 m apart: scattered noise, never twice in one place
    assert echoes.confirmed_cells() == []


def test_the_nearest_confirmed_cell_is_found_within_the_radius_only() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    echoes.add(20.2, 0.2)
    echoes.add(20.3, 0.1)
    assert echoes.nearest_confirmed_m(14.0, 0.25, 7.0) == pytest.approx(6.25)
    assert echoes.nearest_confirmed_m(12.0, 0.25, 7.0) == math.inf
    assert not echoes.confirmed_within(12.0, 0.25, 7.0)


def _pairs_and_singles(rng: random.Random) -> EchoMap:
    """60 echoes over a 40 x 40 m patch, half of them with a second one within 0.3 m (which
    confirms it)."""
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    for _ in range(60):
        x, y = rng.uniform(0.0, 40.0), rng.uniform(0.0, 40.0)
        echoes.add(x, y)
        if rng.random() < 0.5:
            echoes.add(x + rng.uniform(-0.3, 0.3), y + rng.uniform(-0.3, 0.3))
    return echoes


@pytest.mark.parametrize("seed", range(4))
def test_a_confirmed_echo_within_the_radius_is_found_exactly_when_the_nearest_lies_within_it(
    seed: int,
) -> None:
    """GIVEN echoes in pairs and alone over a 40 x 40 m patch WHEN points anywhere near it ask
    for a confirmed echo within radii of 0 to 6 m THEN the answer, which stops at the first one
    found, is exactly whether the nearest confirmed cell lies within the radius, and both
    answers come up."""
    rng = random.Random(seed)
    echoes = _pairs_and_singles(rng)
    answers = []
    for _ in range(3000):
        x, y, r = rng.uniform(-5.0, 45.0), rng.uniform(-5.0, 45.0), rng.uniform(0.0, 6.0)
        within = echoes.confirmed_within(x, y, r)
        assert within == (echoes.nearest_confirmed_m(x, y, r) <= r)
        answers.append(within)
    assert 300 < sum(answers) < 2700


@pytest.mark.parametrize("seed", range(3))
def test_a_segments_nearest_confirmed_echo_is_the_nearest_of_points_along_it(seed: int) -> None:
    """GIVEN echoes in pairs and alone over a 40 x 40 m patch WHEN segments anywhere near it
    ask for the nearest confirmed echo within 0-6 m THEN the answer is the smallest distance
    from points 1 cm apart along the segment (to a cell's centre, within the radius; inf when
    none), and both answers come up."""
    rng = random.Random(seed)
    echoes = _pairs_and_singles(rng)
    found = 0
    for _ in range(150):
        a = (rng.uniform(-5.0, 45.0), rng.uniform(-5.0, 45.0))
        b = (a[0] + rng.uniform(-8.0, 8.0), a[1] + rng.uniform(-8.0, 8.0))
        radius = rng.uniform(0.0, 6.0)
        steps = math.ceil(math.dist(a, b) / 0.01)
        sampled = min(
            echoes.nearest_confirmed_m(
                a[0] + k / steps * (b[0] - a[0]), a[1] + k / steps * (b[1] - a[1]), radius
            )
            for k in range(steps + 1)
        )
        nearest = echoes.nearest_confirmed_to_segment_m(a, b, radius)
        if sampled == math.inf:
            assert nearest == math.inf
        else:
            found += 1
            assert sampled - 0.01 <= nearest <= sampled + 1e-9
    assert 20 < found < 130


def test_the_map_is_bounded() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=1, max_cells=3)
    for k in range(10):
        echoes.add(float(k), 0.0)
    assert len(echoes) == 3


def test_a_ray_that_met_an_echo_beyond_refutes_the_echoes_it_crossed() -> None:
    """GIVEN two spurious echoes that fell together (a confirmed cell) WHEN a ping crosses them
    and meets an echo 4 m beyond THEN the cell loses one echo and is no longer confirmed, and
    a second crossing forgets it; a ray that stops short of them refutes nothing."""
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    echoes.add(5.1, 0.2)
    echoes.add(5.2, 0.1)
    assert echoes.confirmed_within(5.0, 0.0, 1.0)
    assert echoes.refute_ray(0.0, 0.25, 1.0, 0.0, 4.5) == 0
    assert echoes.confirmed_within(5.0, 0.0, 1.0)
    assert echoes.refute_ray(0.0, 0.25, 1.0, 0.0, refute_reach_m(9.0, 1.0, 6.0)) == 1
    assert not echoes.confirmed_within(5.0, 0.0, 1.0)  # one echo left: as good as spurious
    assert len(echoes) == 1
    echoes.refute_ray(0.0, 0.25, 1.0, 0.0, 6.0)
    assert len(echoes) == 0
    # An echo there again is one echo, not a third: the cell starts afresh.
    assert not echoes.add(5.1, 0.2)


def test_a_face_hit_head_on_keeps_its_confirmation_through_a_ray_beside_it() -> None:
    """GIVEN a wall along x = 10 hit head-on from the west, 3 echoes per cell WHEN a ray runs
    north 0.3 m west of it THEN no cell of the wall is crossed or refuted."""
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    for k in range(20):
        for _ in range(3):
            echoes.add(10.05, 0.25 + 0.5 * k)
    before = echoes.confirmed_cells()
    assert echoes.refute_ray(9.7, 0.0, 0.0, 1.0, 6.0) == 0
    assert echoes.confirmed_cells() == before


def test_a_refuted_neighbour_unconfirms_only_what_it_alone_confirmed() -> None:
    """GIVEN a cell with 3 echoes and a neighbour with 1 (both confirmed by the block) WHEN the
    neighbour's echo is refuted THEN the neighbour is forgotten and the 3-echo cell stays."""
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    for _ in range(3):
        echoes.add(2.25, 2.25)
    echoes.add(2.75, 2.25)
    assert echoes.confirmed_cells() == [(2.25, 2.25), (2.75, 2.25)]
    echoes.refute_ray(2.75, 0.0, 0.0, 1.0, 3.0)  # north through (2.75, 2.25) only
    assert echoes.confirmed_cells() == [(2.25, 2.25)]
    assert echoes.nearest_confirmed_m(2.75, 2.25, 1.0) == pytest.approx(0.5)


def test_the_refuting_reach_stops_short_of_the_echo_and_near_the_vehicle() -> None:
    assert refute_reach_m(None, 1.0, 6.0) == 0.0  # no echo: perhaps a dropout
    assert refute_reach_m(0.6, 1.0, 6.0) == 0.0
    assert refute_reach_m(4.0, 1.0, 6.0) == pytest.approx(3.0)
    assert refute_reach_m(14.0, 1.0, 6.0) == pytest.approx(6.0)


def _hover_sweep(echoes: EchoMap, config: MissionConfig, ring_m: float) -> None:
    """One whole-circle sweep, 5 deg apart, from (0, 0) inside a ring of walls ``ring_m``
    away in every direction (each ping meets the ring), refuting as the loop does."""
    for k in range(72):
        bearing = math.radians(5.0 * k)
        ux, uy = math.sin(bearing), math.cos(bearing)
        reach = refute_reach_m(ring_m, config.echo_refute_margin_m, config.echo_refute_range_m)
        echoes.refute_ray(0.0, 0.0, ux, uy, reach)
        echoes.add(ring_m * ux, ring_m * uy)


def test_by_default_spurious_echoes_beside_a_hovering_vehicle_do_not_last() -> None:
    """GIVEN a vehicle hovering 2.5 m inside a ring of walls, and two spurious echoes that fell
    together 0.8 m east of it (a confirmed cell, as thousands of sweeps make) WHEN it sweeps the
    whole circle twice with the default mission config THEN the pair is refuted (the nearest
    confirmed echo is the ring, 2.5 m off) while the ring stays confirmed all round; with
    refutation off (0 m) the pair stays 0.8 m off, nearer than the 1.5 m an escape's step
    keeps."""
    for refute_m, nearest_m in ((MissionConfig().echo_refute_range_m, 2.5), (0.0, 0.8)):
        config = MissionConfig(echo_refute_range_m=refute_m)
        echoes = EchoMap(cell_m=0.5, confirm_hits=2)
        echoes.add(0.80, 0.05)
        echoes.add(0.85, 0.10)
        for _ in range(2):
            _hover_sweep(echoes, config, 2.5)
        assert echoes.nearest_confirmed_m(0.0, 0.0, 5.0) == pytest.approx(nearest_m, abs=0.36)
        ring = [math.radians(a) for a in range(0, 360, 5)]
        assert all(echoes.confirmed(2.5 * math.sin(a), 2.5 * math.cos(a)) for a in ring)


def test_a_forgotten_confirmed_echo_in_the_corridor_is_listed_until_seen_again() -> None:
    """GIVEN a corner confirmed (two echoes; its cell's centre 1.25 m left of a course due north
    and 1.25 m ahead), a confirmed echo behind the vehicle and one 3 m aside
    WHEN the corridor (6 m ahead, 2 m aside, up to 80 deg off the course) is asked about
    THEN nothing is listed while B2 holds them; once a strip holding them all has left B2's
    window, the corner alone is listed (45 deg off the course), not when asked up to 40 deg;
    marked seen it is not listed again, and a new echo there, after it was forgotten again,
    puts it back too. A new session forgets every confirmed cell."""
    echoes = EchoMap(0.5, confirm_hits=2)
    for x, y in ((-1.4, 1.4), (-1.4, 1.4), (0.0, -3.0), (0.0, -3.1), (3.0, 2.0), (3.1, 2.0)):
        echoes.add(x, y)

    def listed(off_deg: float = 80.0) -> list[tuple[tuple[int, int], float]]:
        return echoes.forgotten_ahead(0.0, 0.0, 0.0, 6.0, 2.0, off_deg)

    assert listed() == []
    assert echoes.forget_within(-10.0, -10.0, 10.0, 10.0) == 4
    found = listed()
    assert [cell for cell, _ in found] == [(-3, 2)]
    assert found[0][1] == pytest.approx(45.0)
    assert listed(off_deg=40.0) == []
    echoes.mark_seen([(-3, 2)])
    assert listed() == []
    echoes.forget_within(-2.0, 1.0, -1.0, 2.0)
    assert [cell for cell, _ in listed()] == [(-3, 2)]
    echoes.add(-1.3, 1.3)
    assert listed() == []
    echoes.forget_all()
    assert len(echoes.forgotten) == len(echoes.confirmed_cells()) == 4


def test_a_confirmed_echo_the_course_passes_is_listed_until_looked_at_and_again_after_an_echo() -> (
    None
):
    """GIVEN a corner confirmed (its cell's centre 1.25 m left of a course due north and 1.25 m
    ahead), a confirmed echo behind the vehicle and one 3 m aside WHEN the corridor (6 m ahead,
    2 m aside, up to 80 deg off the course) is asked which confirmed cells it passes THEN the
    corner alone is listed, 45 deg off the course, though B2's window still holds it; once
    looked at it is not listed again until a new echo there; a cell looked at that B2's window
    then drops is listed again, and looked at once more it is not."""
    echoes = EchoMap(0.5, confirm_hits=2)
    for x, y in ((-1.4, 1.4), (-1.4, 1.4), (0.0, -3.0), (0.0, -3.1), (3.0, 2.0), (3.1, 2.0)):
        echoes.add(x, y)

    def passed() -> list[tuple[tuple[int, int], float]]:
        return echoes.forgotten_ahead(0.0, 0.0, 0.0, 6.0, 2.0, 80.0, passed=True)

    found = passed()
    assert [cell for cell, _ in found] == [(-3, 2)]
    assert found[0][1] == pytest.approx(45.0)
    assert echoes.forgotten_ahead(0.0, 0.0, 0.0, 6.0, 2.0, 80.0) == []
    echoes.mark_seen([(-3, 2)])
    assert passed() == []
    echoes.add(-1.3, 1.3)
    assert [cell for cell, _ in passed()] == [(-3, 2)]
    echoes.mark_seen([(-3, 2)])
    assert passed() == []
    echoes.forget_within(-2.0, 1.0, -1.0, 2.0)
    assert [cell for cell, _ in passed()] == [(-3, 2)]
    echoes.mark_seen([(-3, 2)])
    assert passed() == []
