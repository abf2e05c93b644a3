"""The goals of a fuzz campaign and its human table (pure: a result in, text out)."""

from __future__ import annotations

from bench.table import render

P99_FACTOR = 2.0
"""Goal: the good client's p99 under fuzz is at most this many times its quiet p99."""

RSS_TOTAL_KIB = 5 * 1024
"""Goal: B2's VmRSS from before the fuzz to after the malicious sizes grows less than this
(it includes the allocator warming up to the new code paths in the first ~30k frames)."""
RSS_HALF_KIB = 1024
"""Goal: VmRSS growth over the second half of the fuzz (flat once warm)."""
RSS_SIZES_KIB = 2048
"""Goal: VmRSS growth over the malicious sizes."""


def rss_growth_kib(result: dict) -> dict[str, int]:
    """B2's VmRSS growth in KiB: over everything, over the second half of the fuzz (from the
    sample nearest half way to the end of the fuzz), and over the malicious sizes."""
    rss = result["rss_kib"]
    trace = rss["during_fuzz"]
    half = min(trace, key=lambda sample: abs(sample[0] - result["frames"] / 2))[1] if trace else 0
    after_fuzz = rss["after_fuzz"]["VmRSS"]
    return {
        "total": rss["after_sizes"]["VmRSS"] - rss["before_fuzz"]["VmRSS"],
        "second_half": after_fuzz - half if trace else 0,
        "sizes": rss["after_sizes"]["VmRSS"] - after_fuzz,
    }


def goals(result: dict) -> list[tuple[str, object, object, bool]]:
    """(goal, measured, limit, met) for the campaign."""
    growth = rss_growth_kib(result)
    quiet, loud = result["good_quiet"], result["good_fuzzed"]
    answered = bool(result["b2_alive"] and result["final_probe"]["heading"] is not None)
    lost = loud["timeouts"] + quiet["timeouts"]
    return [
        ("B2 alive and answering afterwards", answered, True, answered),
        ("replies that differ from the oracle", result["mismatch_count"], 0,
         result["mismatch_count"] == 0 and result["lost"] == 0),
        ("good client replies lost", lost, 0, lost == 0),
        ("good client p99 fuzzed / quiet", result["p99_ratio"], P99_FACTOR,
         result["p99_ratio"] <= P99_FACTOR),
        ("B2 VmRSS growth, fuzz + sizes, KiB", growth["total"], RSS_TOTAL_KIB,
         growth["total"] < RSS_TOTAL_KIB),
        ("B2 VmRSS growth, 2nd half of fuzz, KiB", growth["second_half"], RSS_HALF_KIB,
         growth["second_half"] < RSS_HALF_KIB),
        ("B2 VmRSS growth, malicious sizes, KiB", growth["sizes"], RSS_SIZES_KIB,
         growth["sizes"] < RSS_SIZES_KIB),
    ]  # fmt: skip


def report(result: dict) -> str:
    """The human table of a fuzz result."""
    quiet, loud = result["good_quiet"], result["good_fuzzed"]
    rss = result["rss_kib"]
    bad = result["malicious"]
    rows = [
        [name, s["n"], s["timeouts"], s["p50_us"], s["p99_us"], s["max_us"]]
        for name, s in (("quiet", quiet), ("under fuzz", loud))
    ]
    mem_rows = [[k, v.get("VmRSS"), v.get("VmHWM")] for k, v in rss.items() if isinstance(v, dict)]
    lines = [
        f"fuzz: {result['frames']} frames (seed {result['seed']}) in {result['seconds']:.1f} s "
        f"= {result['frames_per_s']:.0f} frames/s; {result['replies']} replies checked, "
        f"{result['errors']} ERROR, {result['expected_silent']} needing no reply, "
        f"{result['mismatch_count']} mismatches, {result['internal']} ERROR internal, "
        f"{result['lost']} lost",
        f"kinds: {result['by_kind']}; fuzz rate "
        f"{result['fuzz_rate_hz'] or 'unlimited'}; load average {result['loadavg_before'][0]:.2f}"
        f" before, {result['loadavg_after'][0]:.2f} after ({result['cpus']} CPUs)",
        f"B2 alive: {result['b2_alive']}, final probe {result['final_probe']}, "
        f"{result['b2_log_lines']} log lines",
        "",
        f"good client at {result['rate_hz']:g} Hz, one run: its cycles due while the fuzzer "
        f"sent ({result['bursts']} bursts of {result['burst_s']:g} s) against the others",
        render(["", "n", "lost", "p50 us", "p99 us", "max us"], rows),
        "",
        f"malicious sizes: {bad['frames']} frames, {bad['unanswered']} unanswered, "
        f"replies {bad['replies']}; {bad['oversized_sent']} frames over 1 MiB, "
        f"{bad['oversized_answered']} answered",
        render(["B2 memory", "VmRSS KiB", "VmHWM KiB"], mem_rows),
        "VmRSS KiB during the fuzz (frames sent: KiB): "
        + ", ".join(f"{sent}: {kib}" for sent, kib in rss["during_fuzz"]),
        "",
        render(["goal", "measured", "limit", "met"], [list(g) for g in goals(result)], digits=2),
    ]
    for problem in result["mismatches"]:
        lines.append(f"mismatch: {problem}")
    for problem in result["internal_frames"]:
        lines.append(f"internal: {problem}")
    return "\n".join(lines)
