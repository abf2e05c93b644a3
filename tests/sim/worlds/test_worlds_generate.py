"""sim.worlds: determinism, validity for seeds 1-200, the size distribution, the file round
trip, and clear errors for a bad family, knob or world."""

from __future__ import annotations

import dataclasses
import hashlib
import statistics
from itertools import combinations

import pytest

from protocol.tomlconf import ConfigError
from sim.scenario import Scenario, dumps_scenario, loads_scenario
from sim.world import CircleObstacle, World
from sim.worlds import DESCRIPTIONS, FAMILIES, WorldError, generate, validate
from sim.worlds.base import MAX_SIZE_M, MIN_SIZE_M, START_CLEAR_M
from sim.worlds.draw import Draw, stream_seed
from sim.worlds.shapes_geo import apart


def extent(scenario: Scenario) -> tuple[float, float]:
    xs = [p[0] for p in scenario.world.area]
    ys = [p[1] for p in scenario.world.area]
    return max(xs) - min(xs), max(ys) - min(ys)


def test_families_are_the_issues_with_a_description_each() -> None:
    """GIVEN the package WHEN its families are listed THEN they are the issue's nine, in its
    order, each with a one-line description."""
    assert FAMILIES == (
        "clutter", "corners", "walls", "traps", "gaps", "edges", "waypoints", "shapes", "mixed"
    )  # fmt: skip
    assert set(DESCRIPTIONS) == set(FAMILIES)
    assert all(text and "\n" not in text for text in DESCRIPTIONS.values())


def test_stream_seed_is_fixed_across_runs_and_platforms() -> None:
    """GIVEN a (family, seed) WHEN its stream is seeded THEN the seed is SHA-256's (not the
    salted hash()), and the first draws are the same numbers on every run."""
    expected = int.from_bytes(hashlib.sha256(b"clutter:1").digest()[:8], "big")
    assert stream_seed("clutter", 1) == expected
    a, b = Draw("clutter", 1), Draw("clutter", 1)
    assert [a.unit() for _ in range(5)] == [b.unit() for _ in range(5)]
    assert Draw("clutter", 2).unit() != Draw("clutter", 1).unit()


@pytest.mark.parametrize("family", FAMILIES)
def test_generation_is_deterministic_and_seeds_differ(
    family: str, worlds: dict[str, list[Scenario]]
) -> None:
    """GIVEN a family WHEN a seed is generated again THEN the file text is identical; and the
    200 seeds give 200 different worlds."""
    texts = [dumps_scenario(s) for s in worlds[family]]
    for seed in (1, 2, 100):
        assert dumps_scenario(generate(family, seed)) == texts[seed - 1]
    assert len(set(texts)) == len(texts)


@pytest.mark.parametrize("family", FAMILIES)
def test_every_world_is_valid_for_seeds_1_to_200(
    family: str, worlds: dict[str, list[Scenario]]
) -> None:
    """GIVEN seeds 1-200 of a family WHEN generated THEN each is a valid world with obstacles:
    named after its family and seed, the start clear of every obstacle by r_r + d_s (3 m)."""
    for seed, scenario in enumerate(worlds[family], start=1):
        validate(scenario, family)
        assert scenario.name.startswith(f"{family}-{seed}")
        assert scenario.seed == seed
        assert scenario.world.obstacles, scenario.name
        sx, sy = scenario.start_x_m, scenario.start_y_m
        assert scenario.world.signed_distance_m(sx, sy) >= START_CLEAR_M - 1e-9


def test_areas_span_60_x_40_to_300_x_200_mostly_small(
    worlds: dict[str, list[Scenario]],
) -> None:
    """GIVEN the 200 clutter worlds WHEN their areas are measured THEN every side is within
    40-300 m, the longer one at least 60 m; the median longer side is about 90 m (t = u ** 3)
    and the largest reach 250 m or more; both orientations occur."""
    sizes = [extent(s) for s in worlds["clutter"]]
    longer = [max(s) for s in sizes]
    shorter = [min(s) for s in sizes]
    assert min(longer) >= MIN_SIZE_M[0] and max(longer) <= MAX_SIZE_M[0]
    assert min(shorter) >= MIN_SIZE_M[1] and max(shorter) <= MAX_SIZE_M[1]
    assert 75.0 <= statistics.median(longer) <= 110.0
    assert max(longer) >= 250.0
    assert sum(w > h for w, h in sizes) not in (0, len(sizes))


def test_knobs_set_the_area_and_count() -> None:
    """GIVEN width, height and count knobs WHEN a world is generated THEN it has that area and
    that many obstacles (room permitting)."""
    scenario = generate("clutter", 5, width_m=120.0, height_m=80, count=6)
    assert extent(scenario) == (120.0, 80.0)
    assert len(scenario.world.obstacles) == 6
    assert generate("mixed", 5, width_m=70.0, height_m=50.0).world.area[2] == (70.0, 50.0)


@pytest.mark.parametrize("family", FAMILIES)
def test_round_trip_through_the_scenario_file(
    family: str, worlds: dict[str, list[Scenario]]
) -> None:
    """GIVEN generated worlds WHEN written (with or without the default settings) and read
    back THEN the scenario is equal."""
    for scenario in worlds[family][:30]:
        assert loads_scenario(dumps_scenario(scenario)) == scenario
        assert loads_scenario(dumps_scenario(scenario, defaults=False)) == scenario


def test_bad_family_and_knobs_give_clear_errors() -> None:
    """GIVEN a bad family, an unknown knob, a value out of range or a bad seed WHEN generating
    THEN the ConfigError names it."""
    with pytest.raises(ConfigError, match=r"'nope': unknown family \(known: clutter, corners"):
        generate("nope", 1)
    with pytest.raises(ConfigError, match=r"worlds clutter: countt: unknown key"):
        generate("clutter", 1, countt=3)
    with pytest.raises(ConfigError, match=r"worlds gaps: gap_factor: must be <= 10.0, got 11"):
        generate("gaps", 1, gap_factor=11)
    with pytest.raises(ConfigError, match=r"worlds shapes: kind: expected one of L, U, irr"):
        generate("shapes", 1, kind="O")
    with pytest.raises(ConfigError, match=r"min_size_m \(9.0\) must not exceed max_size_m"):
        generate("clutter", 1, min_size_m=9.0, max_size_m=3.0)
    with pytest.raises(ConfigError, match=r"families: unknown family 'rocks'"):
        generate("mixed", 1, families=["rocks"])
    with pytest.raises(ConfigError, match=r"seed: must be an integer >= 0, got -1"):
        generate("walls", -1)


def test_validate_refuses_a_broken_world() -> None:
    """GIVEN valid worlds WHEN an obstacle is moved next to the start, a world is checked
    against a stricter family, or the start is moved off the first lane THEN validate names
    the rule broken."""
    clutter = generate("clutter", 3)
    near = CircleObstacle((clutter.start_x_m + 3.5, clutter.start_y_m), 1.0)
    crowded = dataclasses.replace(
        clutter, world=World(clutter.world.area, (*clutter.world.obstacles, near))
    )
    with pytest.raises(WorldError, match=r"obstacles\[\d+\] is 2.50 m from the start"):
        validate(crowded, "clutter")
    with pytest.raises(WorldError, match=r"crosses the area's edge"):
        validate(generate("edges", 3), "clutter")
    with pytest.raises(WorldError, match=r"overlap"):
        overlapping = next(
            s for s in (generate("clutter", n) for n in range(1, 50)) if _overlaps(s)
        )
        validate(overlapping, "corners")
    moved = dataclasses.replace(clutter, start_y_m=clutter.start_y_m + 1.0)
    moved = dataclasses.replace(moved, start_x_m=moved.start_x_m + 3.0)
    with pytest.raises(WorldError, match=r"from the first lane's start"):
        validate(moved, "clutter")
    with pytest.raises(WorldError, match=r"unknown family 'nope'"):
        validate(clutter, "nope")


def _overlaps(scenario: Scenario) -> bool:
    return any(not apart(a, b) for a, b in combinations(scenario.world.obstacles, 2))
