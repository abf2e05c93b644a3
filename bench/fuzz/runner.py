"""The whole ``auh-bench fuzz`` run against one fresh ``auh-b2``: the good client beside the
campaign, the malicious sizes, B2's memory before and after, and the final probe (see
:mod:`bench.fuzz` for the steps)."""

from __future__ import annotations

import math
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from bench import procs, stats
from bench.b2proc import start_loopback_b2
from bench.fuzz.campaign import run_campaign
from bench.fuzz.good import finish_good, good_summary, probe, split_by_windows, start_good
from bench.fuzz.malicious import send_malicious
from bench.memory import memory_kib


@dataclass(frozen=True)
class FuzzOptions:
    """Size of the campaign and of the good client's runs."""

    frames: int = 100_000
    seed: int = 1
    rate_hz: float = 100.0
    quiet_seconds: float = 2.0
    """The good client's quiet lead before the first burst."""
    malicious_rounds: int = 300
    oversized: int = 20
    fuzz_rate_hz: float = 0.0
    """Fuzz frames per second; 0: as fast as the reply window allows (B2 saturated)."""
    burst_s: float = 1.0
    """The fuzzer sends for this long, then pauses as long, so the good client's quiet and
    fuzzed cycles interleave over the same minutes of a shared machine."""
    ready_timeout_s: float = 300.0


def run(options: FuzzOptions) -> dict:
    """The whole campaign against one fresh ``auh-b2``: the ``auh-bench fuzz`` JSON."""
    with tempfile.TemporaryDirectory(prefix="auh-fuzz-") as tmp:
        b2_log = Path(tmp) / "b2.log"
        b2, endpoint = start_loopback_b2(b2_log, options.ready_timeout_s)
        try:
            memory_start = memory_kib(b2.pid)
            good_log = Path(tmp) / "good.log"
            good = start_good(endpoint, options.rate_hz, good_log, None)
            try:
                # HELLO, warm-up, then a quiet lead before the first burst.
                time.sleep(1.0 + options.quiet_seconds)
                memory_before_fuzz = memory_kib(b2.pid)
                load_before = os.getloadavg()
                rss_trace: list[tuple[int, int]] = []

                def alive(sent: int) -> bool:
                    if procs.exited(b2):
                        return False
                    if sent % 10_000 == 0:
                        rss_trace.append((sent, memory_kib(b2.pid)["VmRSS"]))
                    return True

                campaign = run_campaign(
                    endpoint,
                    options.frames,
                    options.seed,
                    alive,
                    options.fuzz_rate_hz,
                    options.burst_s,
                )
                load_after = os.getloadavg()
            except BaseException:
                good.kill()
                good.communicate()
                raise
            # communicate() closes the client's stdin, which is its signal to stop.
            raw = finish_good(good, good_log, 120.0)
            memory_after_fuzz = memory_kib(b2.pid)
            sizes = send_malicious(endpoint, options.malicious_rounds, options.oversized)
            memory_after_sizes = memory_kib(b2.pid)
            b2_alive = not procs.exited(b2)
            final = probe(endpoint) if b2_alive else {"welcome": False, "heading": None}
        finally:
            usage = procs.stop(b2)
        with b2_log.open(encoding="utf-8", errors="replace") as lines:
            log_lines = sum(1 for _ in lines)
    quiet, loud = split_by_windows(raw["intended_ns"], raw["latencies_ns"], campaign.windows_ns)
    quiet_s, loud_s = good_summary(quiet), good_summary(loud)
    return {
        "frames": campaign.frames,
        "by_kind": campaign.by_kind,
        "replies": campaign.replies,
        "errors": campaign.errors,
        "expected_silent": campaign.expected_silent,
        "mismatch_count": campaign.mismatch_count,
        "mismatches": campaign.mismatches,
        "internal": campaign.internal,
        "internal_frames": campaign.internal_frames,
        "lost": campaign.lost,
        "seconds": campaign.seconds,
        "frames_per_s": campaign.frames / campaign.seconds if campaign.seconds else math.nan,
        "seed": options.seed,
        "fuzz_rate_hz": options.fuzz_rate_hz,
        "loadavg_before": load_before,
        "loadavg_after": load_after,
        "cpus": os.cpu_count(),
        "b2_alive": b2_alive,
        "b2_exit": usage.returncode,
        "b2_log_lines": log_lines,
        "final_probe": final,
        "good_quiet": quiet_s,
        "good_fuzzed": loud_s,
        "p99_ratio": stats.ratio(float(loud_s["p99_us"]), float(quiet_s["p99_us"])),
        "rate_hz": options.rate_hz,
        "bursts": len(campaign.windows_ns),
        "burst_s": options.burst_s,
        "malicious": sizes,
        "rss_kib": {
            "start": memory_start,
            "before_fuzz": memory_before_fuzz,
            "after_fuzz": memory_after_fuzz,
            "after_sizes": memory_after_sizes,
            "during_fuzz": rss_trace,
        },
    }
