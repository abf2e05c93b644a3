"""``auh-bench vfh``: the numba VFH+ kernels against the numpy reference, and B2's service time.

Three inputs, each fused into a fresh B2 session's certainty grid by the session itself and cut
out as the active window (default grid, window and 360 sectors, the benchmark HELLO):

* ``sparse``: five pings 2 deg apart across the bow at a wall 8 m ahead (a few echoes);
* ``dense``: the full 360-ping sweep 6 m from a wall that every latency run sends;
* ``fan``: the paper's narrow fan as B1 sweeps it (:func:`controller_b1.sweep.sweep_bearings`,
  Table 1's detection number and 1 deg step) at a wall at the 5 m danger range.

Each stage and the whole decision (stages 1-4) run on the same window in both implementations;
every call is timed on its own with ``perf_counter_ns`` and the figures are nearest-rank
percentiles. The numba total is :func:`avoider_b2.vfh.decide_kernel`, called as B2's session
calls it; the reference total is :func:`avoider_b2.reference.decide_window`. The service time is
the socket-free path of one request cycle through :class:`avoider_b2.Avoider`: decode RANGES,
fuse, decode DECIDE, decide, encode HEADING. The ping fusion is what B1's control loop sends
B2 while flying: RANGES of one ping each, at seeded random bearings and ranges from one pose,
fused one by one into a session whose HELLO gives the beam width (0, the paper's ray; 10 deg,
the realistic profile's; 25 deg, the Ping2's), with the cone's clearing (``grid.cone_clearing``)
on and off.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from avoider_b2 import reference
from avoider_b2.avoider import Avoider, turning_radius_m
from avoider_b2.config import B2Config
from avoider_b2.service import B2Service
from avoider_b2.vfh import (
    binary_histogram,
    candidate_directions,
    decide_kernel,
    gather_active,
    masked_histogram,
    primary_histogram,
    select_direction,
    turning_limits,
)
from avoider_b2.vfh.pipeline import Workspace
from bench import context, stats
from bench.payload import (
    MAX_RANGE_M,
    SPEED_MPS,
    TARGET_AHEAD_M,
    WALL_AHEAD_M,
    cycle_frames,
    hello,
    wall_ranges_m,
)
from bench.table import render
from controller_b1.geo import bearing_deg as target_bearing_deg
from controller_b1.sweep import SweepConfig, sweep_bearings
from protocol import Ranges, decode, encode, float32_array

STAGES = ("stage1", "stage2", "stage3", "stage4")
CASE_KEYS = ("numba_p50_us", "numba_p99_us", "reference_p50_us", "speedup")
"""The keys every case promises, before the detail."""

KERNEL_P50_GOAL_US = 20.0
"""Goal: the numba decision (stages 1-4) on the dense window no more than 20 us median."""
SPEEDUP_GOAL = 30.0
"""Goal: at least 30x faster than the reference on the dense window."""


@dataclass(frozen=True)
class Case:
    """One input: pings taken at the origin heading north, and the DECIDE's target and speed."""

    name: str
    bearings_deg: tuple[float, ...]
    ranges_m: tuple[float, ...]


def cases() -> dict[str, Case]:
    """The sparse, dense and fan inputs (see the module docstring)."""
    sparse = tuple(float(b % 360) for b in range(-4, 5, 2))
    dense = tuple(float(b) for b in range(360))
    fan = sweep_bearings(0.0, 0.0, SweepConfig(danger_half_width_deg=0.0))
    danger_m = SweepConfig().danger_range_m
    return {
        "sparse": Case("sparse", sparse, tuple(wall_ranges_m(list(sparse), 8.0, MAX_RANGE_M))),
        "dense": Case("dense", dense, tuple(wall_ranges_m(list(dense), WALL_AHEAD_M, MAX_RANGE_M))),
        "fan": Case("fan", fan, tuple(wall_ranges_m(list(fan), danger_m, MAX_RANGE_M))),
    }


def time_calls(call: Callable[[], object], repeats: int, warmup: int = 5) -> list[int]:
    """Nanoseconds of each of ``repeats`` calls of ``call``, after ``warmup`` untimed ones."""
    for _ in range(warmup):
        call()
    clock = time.perf_counter_ns
    out: list[int] = []
    for _ in range(repeats):
        start = clock()
        call()
        out.append(clock() - start)
    return out


def _figures(numba_ns: list[int], reference_ns: list[int]) -> dict[str, float]:
    fast = stats.latency_stats(numba_ns)
    slow = stats.latency_stats(reference_ns)
    return {
        "numba_p50_us": float(fast["p50_us"]),
        "numba_p99_us": float(fast["p99_us"]),
        "reference_p50_us": float(slow["p50_us"]),
        "speedup": stats.ratio(float(slow["p50_us"]), float(fast["p50_us"])),
        "reference_p99_us": float(slow["p99_us"]),
    }


@dataclass
class Window:
    """One case's active window and everything both implementations need to decide on it."""

    avoider: Avoider
    window: np.ndarray
    px: float
    py: float
    heading_deg: float
    target_deg: float
    turn_cells: float
    echoes: int


def prepare(case: Case) -> Window:
    """Fuse ``case`` into a fresh session's grid and cut out the window at the DECIDE pose."""
    avoider = Avoider.from_hello(hello(0, 0), B2Config())
    echoes = avoider.grid.fuse(0.0, 0.0, case.bearings_deg, case.ranges_m, MAX_RANGE_M)
    params = avoider.params
    window, px, py = avoider.grid.window(0.0, 0.0, params.window_cells)
    turn_m = turning_radius_m(SPEED_MPS, avoider.max_yaw_rate_dps)
    return Window(
        avoider=avoider,
        window=np.ascontiguousarray(window),
        px=float(px),
        py=float(py),
        heading_deg=0.0,
        target_deg=target_bearing_deg(0.0, 0.0, 0.0, TARGET_AHEAD_M),
        turn_cells=turn_m / params.cell_m,
        echoes=echoes,
    )


def measure_case(case: Case, repeats: int, reference_repeats: int) -> dict[str, object]:
    """Every stage and the total, numba against reference, on ``case``'s window."""
    w = prepare(case)
    p = w.avoider.params
    n = p.sectors
    size = p.window_cells
    radius = float(p.window_radius_cells)
    a, b = float(p.magnitude_a), float(p.magnitude_b)
    r_rs = float(p.r_rs_m / p.cell_m)
    tau_low, tau_high = float(p.tau_low), float(p.tau_high)
    mask_c, s_max = float(p.mask_certainty), int(p.s_max)
    mu1, mu2, mu3 = float(p.mu1), float(p.mu2), float(p.mu3)
    heading, target, turn = w.heading_deg, w.target_deg, w.turn_cells
    previous_deg = math.nan
    grid = np.ascontiguousarray(w.window, np.uint8)
    work = Workspace(size, n)
    no_memory = np.zeros(n, np.uint8)

    active = gather_active(grid, 0, 0, size, w.px, w.py, radius, work.dx, work.dy, work.certainty)
    primary_histogram(
        work.dx, work.dy, work.certainty, active, a, b, r_rs, work.scratch, work.primary
    )
    binary_histogram(work.primary, no_memory, tau_low, tau_high, work.binary)
    right, left = turning_limits(
        work.dx, work.dy, work.certainty, active, heading, turn, turn, r_rs, mask_c
    )
    masked_histogram(work.binary, heading, right, left, work.masked)
    count = candidate_directions(work.masked, target, s_max, work.candidates, work.is_target)

    def stage1() -> None:
        k = gather_active(grid, 0, 0, size, w.px, w.py, radius, work.dx, work.dy, work.certainty)
        primary_histogram(
            work.dx, work.dy, work.certainty, k, a, b, r_rs, work.scratch, work.primary
        )

    def stage2() -> None:
        binary_histogram(work.primary, no_memory, tau_low, tau_high, work.binary)

    def stage3() -> None:
        r, l_ = turning_limits(
            work.dx, work.dy, work.certainty, active, heading, turn, turn, r_rs, mask_c
        )
        masked_histogram(work.binary, heading, r, l_, work.masked)

    def stage4() -> None:
        c = candidate_directions(work.masked, target, s_max, work.candidates, work.is_target)
        select_direction(work.candidates, c, target, heading, previous_deg, mu1, mu2, mu3)

    def total() -> int:
        best, *_ = decide_kernel(
            grid,
            0,
            0,
            size,
            w.px,
            w.py,
            radius,
            a,
            b,
            r_rs,
            tau_low,
            tau_high,
            heading,
            target,
            previous_deg,
            turn,
            turn,
            mask_c,
            s_max,
            mu1,
            mu2,
            mu3,
            work.dx,
            work.dy,
            work.certainty,
            work.scratch,
            work.primary,
            no_memory,
            work.binary,
            work.masked,
            work.candidates,
            work.is_target,
        )
        return best

    win, px, py = w.window, w.px, w.py
    ref_primary = reference.primary_histogram(win, px, py, radius, a, b, r_rs, n)
    ref_binary = reference.binary_histogram(ref_primary, no_memory, tau_low, tau_high)
    ref_r, ref_l = reference.turning_limits(win, px, py, radius, heading, turn, turn, r_rs, mask_c)
    ref_masked = reference.masked_histogram(ref_binary, heading, ref_r, ref_l)
    ref_candidates, _ = reference.candidate_directions(ref_masked, target, s_max)
    reference_stages: dict[str, Callable[[], object]] = {
        "stage1": lambda: reference.primary_histogram(win, px, py, radius, a, b, r_rs, n),
        "stage2": lambda: reference.binary_histogram(ref_primary, no_memory, tau_low, tau_high),
        "stage3": lambda: reference.masked_histogram(
            ref_binary,
            heading,
            *reference.turning_limits(win, px, py, radius, heading, turn, turn, r_rs, mask_c),
        ),
        "stage4": lambda: reference.select_direction(
            reference.candidate_directions(ref_masked, target, s_max)[0],
            target,
            heading,
            previous_deg,
            mu1,
            mu2,
            mu3,
        ),
    }

    def reference_total() -> reference.ReferenceDecision:
        return reference.decide_window(
            win, px, py, p, heading, target, previous_deg, turn * p.cell_m, no_memory
        )

    numba_stages = {"stage1": stage1, "stage2": stage2, "stage3": stage3, "stage4": stage4}
    stage_figures = {
        name: _figures(
            time_calls(numba_stages[name], repeats),
            time_calls(reference_stages[name], reference_repeats),
        )
        for name in STAGES
    }
    out: dict[str, object] = dict(
        _figures(time_calls(total, repeats), time_calls(reference_total, reference_repeats))
    )
    best = total()
    numba_heading = None if best < 0 else float(work.candidates[best])
    ref_heading = reference_total().heading_deg
    out.update(
        {
            "pings": len(case.bearings_deg),
            "echoes": w.echoes,
            "active_cells": int(active),
            "blocked_sectors": int(work.binary.sum()),
            "candidates": int(count),
            "reference_candidates": len(ref_candidates),
            "numba_heading_deg": numba_heading,
            "reference_heading_deg": ref_heading,
            "agree": numba_heading == ref_heading
            and bool(np.array_equal(ref_primary, work.primary)),
            "stages": stage_figures,
        }
    )
    return out


def service_time(repeats: int) -> dict[str, object]:
    """One request cycle through the session class without sockets, and through B2's frame
    handler (which adds the session lookup), each timed per cycle."""
    frames = cycle_frames()
    avoider = Avoider.from_hello(hello(0, 0), B2Config())
    parts: dict[str, list[int]] = {k: [] for k in ("decode", "fuse", "decide", "encode")}
    clock = time.perf_counter_ns

    def cycle(record: bool) -> None:
        t0 = clock()
        ranges = decode(frames.ranges)
        t1 = clock()
        avoider.fuse(ranges)  # type: ignore[arg-type]
        t2 = clock()
        request = decode(frames.decide)
        t3 = clock()
        heading = avoider.decide(request, seq=1, stamp_ns=0)  # type: ignore[arg-type]
        t4 = clock()
        encode(heading)
        t5 = clock()
        if record:
            parts["decode"].append(t1 - t0 + t3 - t2)
            parts["fuse"].append(t2 - t1)
            parts["decide"].append(t4 - t3)
            parts["encode"].append(t5 - t4)

    for _ in range(20):
        cycle(False)
    totals: list[int] = []
    for _ in range(repeats):
        start = clock()
        cycle(True)
        totals.append(clock() - start)

    service = B2Service(B2Config())
    peer = b"auh-bench"
    service.handle(peer, [encode(hello(0, 0))], 0.0, 0)

    def handled() -> None:
        service.handle(peer, [frames.ranges], 0.0, 0)
        service.handle(peer, [frames.decide], 0.0, 0)

    handle_stats = stats.latency_stats(time_calls(handled, repeats, warmup=20))
    total_stats = stats.latency_stats(totals)
    return {
        "service_p50_us": float(total_stats["p50_us"]),
        "service_p99_us": float(total_stats["p99_us"]),
        "service_parts_p50_us": {
            name: float(stats.latency_stats(samples)["p50_us"]) for name, samples in parts.items()
        },
        "service_handle_p50_us": float(handle_stats["p50_us"]),
    }


PING_FUSION_CASES = ((0.0, True), (10.0, False), (10.0, True), (25.0, False), (25.0, True))
"""(beam width deg, cone clearing) of the ping fusion figures."""


def _fuse_each(avoider: Avoider, feed: Iterator[Ranges]) -> Callable[[], object]:
    """A call that fuses the next message of ``feed`` into ``avoider``."""
    return lambda: avoider.fuse(next(feed))


def ping_fusion(repeats: int, warmup: int = 20) -> list[dict[str, object]]:
    """Per (beam width, cone clearing): the time to fuse a one-ping RANGES, ``repeats`` pings
    after ``warmup`` untimed ones, at random bearings and ranges (seeded; about a sixth of them
    no echo) from the origin."""
    rng = np.random.default_rng(2024)
    count = warmup + repeats
    messages = [
        Ranges(
            k,
            0,
            0.0,
            0.0,
            0.0,
            MAX_RANGE_M,
            float32_array([bearing]),
            float32_array([min(range_m, MAX_RANGE_M + 1.0)]),
        )
        for k, (bearing, range_m) in enumerate(
            zip(
                rng.uniform(0.0, 360.0, count),
                rng.uniform(0.5, MAX_RANGE_M * 1.2, count),
                strict=True,
            )
        )
    ]
    base = B2Config()
    out: list[dict[str, object]] = []
    for width_deg, clearing in PING_FUSION_CASES:
        config = dataclasses.replace(
            base, grid=dataclasses.replace(base.grid, cone_clearing=clearing)
        )
        session = dataclasses.replace(hello(0, 0), beam_width_deg=width_deg)
        avoider = Avoider.from_hello(session, config)
        fuse_next = _fuse_each(avoider, iter(messages))
        figures = stats.latency_stats(time_calls(fuse_next, repeats, warmup=warmup))
        out.append(
            {
                "beam_width_deg": width_deg,
                "cone_clearing": clearing,
                "p50_us": float(figures["p50_us"]),
                "p99_us": float(figures["p99_us"]),
            }
        )
    return out


def run(repeats: int = 2000, reference_repeats: int | None = None) -> dict:
    """The ``auh-bench vfh`` JSON."""
    slow_repeats = reference_repeats if reference_repeats is not None else max(20, repeats // 10)
    result: dict[str, object] = {
        "cases": {name: measure_case(case, repeats, slow_repeats) for name, case in cases().items()}
    }
    result.update(service_time(repeats))
    result["ping_fusion"] = ping_fusion(repeats)
    result["repeats"] = {"numba": repeats, "reference": slow_repeats}
    result["context"] = context.capture()
    return result


def goals(result: dict) -> list[tuple[str, float, float, bool]]:
    """The VFH+ goals on the dense window as (name, measured, limit, met)."""
    dense = result["cases"]["dense"]
    p50, speedup = dense["numba_p50_us"], dense["speedup"]
    return [
        ("dense numba stages 1-4 p50 <= 20 us", p50, KERNEL_P50_GOAL_US, p50 <= KERNEL_P50_GOAL_US),
        ("dense speedup >= 30x", speedup, SPEEDUP_GOAL, speedup >= SPEEDUP_GOAL),
    ]


def report(result: dict) -> str:
    """The human tables of a VFH+ result."""
    rows = []
    for name, case in result["cases"].items():
        for stage in STAGES:
            s = case["stages"][stage]
            rows.append(
                [
                    f"{name} {stage}",
                    s["numba_p50_us"],
                    s["numba_p99_us"],
                    s["reference_p50_us"],
                    s["speedup"],
                ]
            )
        rows.append(
            [
                f"{name} total",
                case["numba_p50_us"],
                case["numba_p99_us"],
                case["reference_p50_us"],
                case["speedup"],
            ]
        )
    head = ["", "numba p50 us", "numba p99 us", "reference p50 us", "speedup"]
    facts = [
        [
            name,
            c["pings"],
            c["echoes"],
            c["active_cells"],
            c["blocked_sectors"],
            c["numba_heading_deg"],
            c["agree"],
        ]
        for name, c in result["cases"].items()
    ]
    parts = result["service_parts_p50_us"]
    ctx = result["context"]
    goal_rows = [[name, measured, limit, met] for name, measured, limit, met in goals(result)]
    return "\n".join(
        [
            f"vfh: {result['repeats']['numba']} numba / {result['repeats']['reference']} "
            "reference calls per figure",
            render(head, rows, digits=2),
            "",
            render(["case", "pings", "echoes", "active", "blocked", "heading", "agree"], facts),
            "",
            f"service (decode, fuse, decide, encode; no network): p50 "
            f"{result['service_p50_us']:.1f} us, p99 {result['service_p99_us']:.1f} us "
            f"(decode {parts['decode']:.1f}, fuse {parts['fuse']:.1f}, "
            f"decide {parts['decide']:.1f}, encode {parts['encode']:.1f}); "
            f"through B2's frame handler p50 {result['service_handle_p50_us']:.1f} us",
            "",
            render(
                ["one-ping RANGES fused", "beam deg", "cone clearing", "p50 us", "p99 us"],
                [
                    ["", f["beam_width_deg"], f["cone_clearing"], f["p50_us"], f["p99_us"]]
                    for f in result["ping_fusion"]
                ],
                digits=1,
            ),
            "",
            render(["goal", "measured", "limit", "met"], goal_rows, digits=2),
            f"machine: {ctx['cpu_model']}, {ctx['cpu_count']} CPUs, Python {ctx['python']}, "
            f"numpy {ctx['versions']['numpy']}, numba {ctx['versions']['numba']}",
        ]
    )
