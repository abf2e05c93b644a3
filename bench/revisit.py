"""``auh-bench revisit``: what B1's coverage map and revisit planning cost on the host.

The survey: a 300 x 200 m area swept by lanes along x, 8 m apart (w = 5 m, eta = 0.2), with
10 rocks (3-8 m across, echoes every 4 deg around them) and 2 walls 60 m long across the lanes
(echoes every 0.25 m), each echo hit twice; the lanes passing within r_rs of them stop short
(the detour's hole), and 8 more lanes are broken for no reason (holes 20-50 m long). Everything is
drawn from a seeded RNG, so every run plans the same map.

Figures:

- ``plan``: :func:`controller_b1.revisit.plan_revisits` from the area's far corner, the median
  (and max) over ``--runs`` runs, and what it planned; how much the plans raised the process's
  peak RSS (VmHWM, measured first thing, so nothing before them had set it higher): the
  planning scratch B1 pays on top of the map;
- ``escape``: :func:`controller_b1.deadend.find_escape` from deep inside a 5 m U-trap to a
  point beyond its closed end;
- ``plan_large``: the same on a survey 4 times larger each way (1200 x 800 m), once;
- ``map``: the per-cell bytes of the map for 300 x 200 m and 1 km x 1 km (cell sizes, grids);
- ``stamp``: ``mark_swept`` of one 0.08 m control step (0.8 m/s at 10 Hz) with w = 5 m, timed
  call by call, and ``mark_track`` averaged over the same steps (it stamps every few steps);
  one ping's ``mark_free_ray`` (15 m) and ``mark_echo``, averaged.
  Their sum with B1's control step (146.4 us, ``auh-bench sil``) is the budget they spend from.
"""

from __future__ import annotations

import math
import os
import random
import time
from collections.abc import Callable

from bench import stats
from bench.memory import memory_kib
from bench.table import render
from controller_b1.covermap import CoverMap
from controller_b1.deadend import find_escape
from controller_b1.revisit import Geometry, plan_revisits

WIDTH_M, HEIGHT_M = 300.0, 200.0
SWATH_M = 5.0
SPACING_M = 8.0
GEOMETRY = Geometry(1.0, 2.0, SWATH_M, SPACING_M, 90.0)
ROCKS = 10
HOLES = 8
WALLS = 2
SEED = 13
RUNS = 7
LARGE_SCALE = 4
"""The large survey: 1200 x 800 m (its map gets 0.99 m cells), 16 times the rocks, walls and
holes, planned once."""
STAMP_CALLS = 5000


def survey(seed: int = SEED, scale: int = 1) -> tuple[CoverMap, int]:
    """The benchmark's map (see the module docstring) and its number of echo points.
    ``scale``: the area's sides times this, with as many more rocks, walls and holes as area."""
    width, height = scale * WIDTH_M, scale * HEIGHT_M
    rocks, walls, holes = (n * scale * scale for n in (ROCKS, WALLS, HOLES))
    rng = random.Random(seed)
    area = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    # An exact ray's map, as B1 builds it for GEOMETRY's centre routes (Revisits).
    cmap = CoverMap.for_area(area, fence_margin_m=2.0, confirm_blocks=GEOMETRY.centre_routes)
    breaks: dict[float, list[tuple[float, float]]] = {}
    lane_ys = [4.0 + SPACING_M * k for k in range(int(height / SPACING_M))]
    echoes = 0
    for _ in range(rocks):
        radius = rng.uniform(1.5, 4.0)
        cx, cy = rng.uniform(30.0, width - 30.0), rng.uniform(20.0, height - 20.0)
        for k in range(90):
            a = math.radians(4.0 * k)
            for _ in range(2):
                cmap.mark_echo(cx + radius * math.cos(a), cy + radius * math.sin(a))
            echoes += 1
        _break_lanes(breaks, lane_ys, cx - radius, cx + radius, cy - radius, cy + radius)
    for _ in range(walls):
        # Walls across the lanes: the transits between the holes they leave need A*.
        cx, cy = rng.uniform(60.0, width - 60.0), rng.uniform(50.0, height - 50.0)
        echoes += _wall(cmap, (cx, cy - 30.0), (cx, cy + 30.0))
        _break_lanes(breaks, lane_ys, cx, cx, cy - 30.0, cy + 30.0)
    for _ in range(holes):
        y = rng.choice(lane_ys)
        x = rng.uniform(20.0, width - 70.0)
        breaks.setdefault(y, []).append((x, x + rng.uniform(20.0, 50.0)))
    for y in lane_ys:
        x = 0.0
        for a, b in sorted(breaks.get(y, [])):
            if a > x:
                cmap.mark_swept(x, y, a, y, SWATH_M)
            x = max(x, b)
        if x < width:
            cmap.mark_swept(x, y, width, y, SWATH_M)
    return cmap, echoes


def _break_lanes(
    breaks: dict[float, list[tuple[float, float]]],
    lane_ys: list[float],
    x0: float,
    x1: float,
    y0: float,
    y1: float,
) -> None:
    """The lanes passing within r_rs of the box [x0, x1] x [y0, y1] stop short of it (the
    detour left a hole on both sides)."""
    reach = GEOMETRY.clearance_m
    for y in lane_ys:
        if y0 - reach < y < y1 + reach:
            breaks.setdefault(y, []).append((x0 - reach - 5.0, x1 + reach + 5.0))


def _u_trap(cmap: CoverMap) -> tuple[tuple[float, float], tuple[float, float]]:
    """A U-trap 5 m wide and 20 m deep near the area's west edge (clear of the seeded rocks and
    walls), open to the west; the pose deep inside it and a goal beyond its closed end."""
    x0, y0 = 12.0, 100.0
    for a, b in (((x0, y0 - 2.5), (x0 + 20.0, y0 - 2.5)), ((x0, y0 + 2.5), (x0 + 20.0, y0 + 2.5))):
        _wall(cmap, a, b)
    _wall(cmap, (x0 + 20.0, y0 - 2.5), (x0 + 20.0, y0 + 2.5))
    return (x0 + 17.0, y0), (x0 + 40.0, y0)


def _wall(cmap: CoverMap, a: tuple[float, float], b: tuple[float, float]) -> int:
    """Echoes every 0.25 m from a to b, each hit twice; returns how many points."""
    n = max(1, math.ceil(math.dist(a, b) / 0.25))
    for k in range(n + 1):
        for _ in range(2):
            cmap.mark_echo(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n)
    return n + 1


def _timed(call: Callable[[], object], runs: int) -> tuple[list[float], object]:
    times, result = [], None
    for _ in range(runs):
        start = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - start)
    return times, result


def measure_plan(runs: int, seed: int = SEED, scale: int = 1) -> dict:
    """The plan's median and max time (s), what it planned, and its growth of peak RSS."""
    cmap, echoes = survey(seed, scale)
    pose = (scale * WIDTH_M, scale * HEIGHT_M)
    before = memory_kib(os.getpid())["VmHWM"]
    times, plan = _timed(lambda: plan_revisits(cmap, pose, GEOMETRY), runs)
    after = memory_kib(os.getpid())["VmHWM"]
    assert plan is not None
    regions = cmap.uncovered_regions(0.0, 2)
    return {
        "area": f"{pose[0]:g} x {pose[1]:g} m",
        "cell_m": cmap.cell_m,
        "runs": runs,
        "median_s": stats.median(times),
        "min_s": min(times),
        "max_s": max(times),
        "echo_points": echoes,
        "uncovered_regions": len(regions),
        "planned_regions": len(plan.regions),  # type: ignore[attr-defined]
        "unreachable": len(plan.unreachable),  # type: ignore[attr-defined]
        "waypoints": len(plan.waypoints),  # type: ignore[attr-defined]
        "transit_m": plan.transit_m,  # type: ignore[attr-defined]
        "passes_m": plan.passes_m,  # type: ignore[attr-defined]
        "covered_fraction": cmap.covered_fraction(),
        "hwm_growth_kib": after - before,
    }


def measure_escape(runs: int) -> dict:
    """find_escape from inside a U-trap on the benchmark's map: median time, trapped, length."""
    cmap, _ = survey()
    pose, goal = _u_trap(cmap)
    times, escape = _timed(lambda: find_escape(cmap, pose, GEOMETRY, goals=[goal]), runs)
    return {
        "median_s": stats.median(times),
        "trapped": getattr(escape, "trapped", None),
        "length_m": getattr(escape, "length_m", math.nan),
    }


def measure_map() -> dict:
    """Per-cell bytes, cell and grid of the map for 300 x 200 m and 1 km x 1 km."""
    out = {}
    for name, (w, h) in (("300x200", (300.0, 200.0)), ("1000x1000", (1000.0, 1000.0))):
        cmap = CoverMap.for_area([(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)])
        out[name] = {
            "cell_m": cmap.cell_m,
            "cols": cmap.cols,
            "rows": cmap.rows,
            "bytes": cmap.memory_bytes(),
        }
    return out


def measure_stamp(calls: int) -> dict:
    """mark_swept per control step, call by call (ns), and mark_track's mean per step."""
    cmap, _ = survey()
    step = 0.08
    samples = []
    for k in range(calls):
        x = 10.0 + (k * step) % (WIDTH_M - 20.0)
        start = time.perf_counter_ns()
        cmap.mark_swept(x, 100.0, x + step, 100.0, SWATH_M)
        samples.append(time.perf_counter_ns() - start)
    swept = stats.latency_stats(samples)
    start = time.perf_counter_ns()
    for k in range(calls):
        cmap.mark_track(10.0 + (k * step) % (WIDTH_M - 20.0), 60.0, SWATH_M)
    track_us = (time.perf_counter_ns() - start) / calls / 1000.0
    # One ping per step: its free ray over the 15 m range, and its echo at the end.
    start = time.perf_counter_ns()
    for k in range(calls):
        x = 10.0 + (k * step) % (WIDTH_M - 20.0)
        a = math.radians(k % 360)
        cmap.mark_free_ray(x, 60.0, x + 15.0 * math.sin(a), 60.0 + 15.0 * math.cos(a))
    ray_us = (time.perf_counter_ns() - start) / calls / 1000.0
    start = time.perf_counter_ns()
    for k in range(calls):
        cmap.mark_echo(10.0 + (k * step) % (WIDTH_M - 20.0), 75.0)
    echo_us = (time.perf_counter_ns() - start) / calls / 1000.0
    return {
        "calls": calls,
        "mark_swept": swept,
        "mark_track_mean_us": track_us,
        "mark_free_ray_mean_us": ray_us,
        "mark_echo_mean_us": echo_us,
    }


def run(runs: int = RUNS, stamp_calls: int = STAMP_CALLS) -> dict:
    """All four measurements, the plan first (see its peak RSS): the ``auh-bench revisit``
    JSON."""
    return {
        "area_m": [WIDTH_M, HEIGHT_M],
        "plan": measure_plan(runs),
        "plan_large": measure_plan(1, scale=LARGE_SCALE),
        "escape": measure_escape(runs),
        "map": measure_map(),
        "stamp": measure_stamp(stamp_calls),
    }


def report(result: dict) -> str:
    """The human tables of a revisit result."""
    plan, escape, stamp = result["plan"], result["escape"], result["stamp"]
    large = result["plan_large"]
    swept = stamp["mark_swept"]
    lines = [
        f"revisit plan, 300 x 200 m, {plan['echo_points']} echo points, "
        f"{plan['uncovered_regions']} uncovered regions "
        f"(covered {100.0 * plan['covered_fraction']:.2f} %), {plan['runs']} runs",
        render(
            ["figure", "value"],
            [
                ["plan median s", plan["median_s"]],
                ["plan min s", plan["min_s"]],
                ["plan max s", plan["max_s"]],
                ["regions planned", plan["planned_regions"]],
                ["regions unreachable", plan["unreachable"]],
                ["waypoints", plan["waypoints"]],
                ["transit m", plan["transit_m"]],
                ["passes m", plan["passes_m"]],
                ["plan's growth of peak RSS MB", plan["hwm_growth_kib"] / 1024.0],
                ["escape from a U-trap, median s", escape["median_s"]],
                ["escape: trapped", escape["trapped"]],
                ["escape length m", escape["length_m"]],
            ],
            digits=3,
        ),
        "",
        f"revisit plan, {large['area']}, {large['echo_points']} echo points, "
        f"{large['uncovered_regions']} uncovered regions, one run: {large['median_s']:.3f} s, "
        f"{large['planned_regions']} regions planned, peak RSS growth "
        f"{large['hwm_growth_kib'] / 1024.0:.3f} MB",
        "",
        "coverage map size",
        render(
            ["area", "cell m", "grid", "bytes"],
            [
                [name, m["cell_m"], f"{m['cols']} x {m['rows']}", m["bytes"]]
                for name, m in result["map"].items()
            ],
            digits=2,
        ),
        "",
        f"swath stamping per 0.08 m control step, w = 5 m, {stamp['calls']} calls",
        render(
            ["call", "p50 us", "p99 us", "max us"],
            [
                ["mark_swept", swept["p50_us"], swept["p99_us"], swept["max_us"]],
                ["mark_track (mean)", stamp["mark_track_mean_us"], None, None],
                ["mark_free_ray 15 m (mean)", stamp["mark_free_ray_mean_us"], None, None],
                ["mark_echo (mean)", stamp["mark_echo_mean_us"], None, None],
            ],
        ),
    ]
    return "\n".join(lines)
