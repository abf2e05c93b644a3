"""The whole ``auh-bench load`` run: one fresh ``auh-b2``, the client processes started together,
B2's VmRSS sampled every second, and every client's answers checked (see :mod:`bench.load`)."""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from bench import procs, stats
from bench.b2proc import start_loopback_b2
from bench.load.checks import client_figures, reference_headings
from bench.memory import memory_kib


@dataclass(frozen=True)
class LoadOptions:
    """How many clients, how fast and how long."""

    clients: int = 8
    rate_hz: float = 200.0
    seconds: float = 60.0
    start_delay_s: float = 5.0
    ready_timeout_s: float = 300.0


def _sample_until(pid: int, until_s: float, every_s: float) -> list[tuple[float, int]]:
    samples = []
    while True:
        now = time.monotonic()
        samples.append((now, memory_kib(pid)["VmRSS"]))
        if now >= until_s:
            return samples
        time.sleep(min(every_s, max(0.0, until_s - now)))


def run(options: LoadOptions) -> dict:
    """One ``auh-b2``, the clients, the checks: the ``auh-bench load`` JSON."""
    references = {i: reference_headings(i) for i in range(options.clients)}
    with tempfile.TemporaryDirectory(prefix="auh-load-") as tmp:
        b2_log = Path(tmp) / "b2.log"
        b2, endpoint = start_loopback_b2(b2_log, options.ready_timeout_s)
        children: list[tuple[subprocess.Popen[bytes], Path]] = []
        try:
            start_at_s = time.monotonic() + options.start_delay_s
            for index in range(options.clients):
                log = Path(tmp) / f"client-{index}.log"
                argv = procs.python_module(
                    "bench.load",
                    "client",
                    endpoint,
                    "--index",
                    str(index),
                    "--rate",
                    repr(options.rate_hz),
                    "--seconds",
                    repr(options.seconds),
                    "--start-at",
                    repr(start_at_s),
                )
                children.append((procs.spawn(argv, log_path=log, stdout=subprocess.PIPE), log))
            time.sleep(max(0.0, start_at_s - time.monotonic() + 0.5))
            samples = _sample_until(b2.pid, start_at_s + options.seconds - 0.5, 1.0)
            raws = []
            for child, log in children:
                try:
                    out, _ = child.communicate(timeout=options.seconds + 120.0)
                except subprocess.TimeoutExpired:
                    child.kill()
                    child.communicate()
                    raise procs.ChildError(
                        f"load client ran over:\n{procs.log_tail(log)}"
                    ) from None
                if child.returncode != 0:
                    raise procs.ChildError(
                        f"load client exited {child.returncode}:\n{procs.log_tail(log)}"
                    )
                raws.append(json.loads(out))
            memory_end = memory_kib(b2.pid)
        finally:
            for child, _ in children:
                if child.poll() is None:
                    child.kill()
                    child.wait()
            usage = procs.stop(b2)
    per_client = [client_figures(raw, references[raw["index"]]) for raw in raws]
    all_latencies = [ns for raw in raws for ns in raw["latencies_ns"]]
    rss = [kib for _, kib in samples]
    return {
        "clients": options.clients,
        "rate_hz": options.rate_hz,
        "seconds": options.seconds,
        "per_client": per_client,
        "decides_sent": sum(c["decides_sent"] for c in per_client),
        "headings_received": sum(c["headings_received"] for c in per_client),
        "lost": sum(c["lost"] for c in per_client),
        "wrong_side": sum(c["wrong_side"] for c in per_client),
        "reference_mismatches": sum(c["reference_mismatches"] for c in per_client),
        "late_starts": sum(c["late_starts"] for c in per_client),
        "latency": stats.latency_stats(all_latencies),
        "rss_kib": {
            "start": rss[0],
            "end": rss[-1],
            "max": max(rss),
            "growth": rss[-1] - rss[0],
            "samples": len(rss),
            "vmhwm_end": memory_end.get("VmHWM"),
        },
        "b2_cpu_s": usage.cpu_s,
        "b2_exit": usage.returncode,
        "cpus": os.cpu_count(),
    }
