"""The goals of a load run and its human table (pure: a result in, text out)."""

from __future__ import annotations

from bench.table import render

RSS_FLAT_KIB = 5 * 1024
"""Goal: B2's VmRSS at the end within 5 MiB of its value at the start."""


def goals(result: dict) -> list[tuple[str, object, object, bool]]:
    """(goal, measured, limit, met) of a load run."""
    growth = result["rss_kib"]["growth"]
    return [
        ("lost replies", result["lost"], 0, result["lost"] == 0),
        ("answers turning the wrong way", result["wrong_side"], 0, result["wrong_side"] == 0),
        (
            "answers differing from the lone-session reference",
            result["reference_mismatches"],
            0,
            result["reference_mismatches"] == 0,
        ),
        ("B2 VmRSS growth start to end, KiB", growth, RSS_FLAT_KIB, abs(growth) <= RSS_FLAT_KIB),
    ]


def report(result: dict) -> str:
    """The human table of a load result."""
    rows = [
        [
            c["index"],
            c["must_turn"],
            c["steady_heading_deg"],
            c["decides_sent"],
            c["headings_received"],
            c["wrong_side"],
            c["reference_mismatches"],
            c["p50_us"],
            c["p99_us"],
            c["max_us"],
        ]
        for c in result["per_client"]
    ]
    head = ["client", "turn", "steady deg", "DECIDE", "HEADING", "wrong", "diff", "p50 us"]
    head += ["p99 us", "max us"]
    lat = result["latency"]
    rss = result["rss_kib"]
    return "\n".join(
        [
            f"load: {result['clients']} clients x {result['rate_hz']:g} Hz x "
            f"{result['seconds']:g} s against one auh-b2 ({result['cpus']} CPUs)",
            render(head, rows),
            f"all clients: p50 {lat['p50_us']:.0f} us, p99 {lat['p99_us']:.0f} us, "
            f"p99.9 {lat['p999_us']:.0f} us, max {lat['max_us']:.0f} us; B2 CPU "
            f"{result['b2_cpu_s']:.1f} s over the run; {result['late_starts']} of "
            f"{result['decides_sent']} cycles started after their slot (clients short of CPU)",
            f"B2 VmRSS: start {rss['start']} KiB, end {rss['end']} KiB, max {rss['max']} KiB "
            f"({rss['samples']} samples), VmHWM {rss['vmhwm_end']} KiB",
            "",
            render(["goal", "measured", "limit", "met"], [list(g) for g in goals(result)]),
        ]
    )
