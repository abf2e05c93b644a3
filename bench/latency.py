"""``auh-bench latency``: the decision round trip against the loopback floor.

Three pairs of processes, one after the other, all with the same payload (:mod:`.payload`):
``raw_tcp`` (plain sockets, the machine's floor), ``zmq_echo`` (DEALER -> ROUTER, our stack's
floor) and ``decision`` (B1's protocol flow against a real ``auh-b2``, plaintext on loopback).
With ``--curve`` a fourth pair, ``decision_curve``, runs the same flow over CURVE (keys made for
the run, B2's ZAP handler on): the CURVE overhead, measured in the same run as its plaintext twin.
Each pair gets a fresh server and a fresh client process, pinned as ``--pin`` says.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import psutil

from bench import context, procs, stats
from bench.table import render
from sim.supervisor import ANY_LOOPBACK_PORT, ready_endpoint

KINDS: tuple[tuple[str, str], ...] = (
    ("raw_tcp", "raw"),
    ("zmq_echo", "zmq"),
    ("decision", "decision"),
)
"""JSON section name and client kind, in the order they run."""

DECISION_P50_RATIO = 1.5
"""Goal: decision p50 at most this many times the zmq_echo p50 of the same run."""
DECISION_P99_RATIO = 2.0
"""Goal: decision p99 at most this many times the zmq_echo p99 of the same run."""
DECISION_P50_BUDGET_US = 40.0
"""Long-term goal: decision p50 no more than the zmq_echo p50 plus this."""
DECISION_P999_BUDGET_US = 1000.0
"""Goal: decision p99.9 under 1 ms at 100 Hz."""


@dataclass(frozen=True)
class LatencyOptions:
    """How long and how fast to run each pair."""

    seconds: float = 10.0
    rate_hz: float = 100.0
    pin: str = "same"
    closed_seconds: float = 2.0
    warmup: int = 100
    timeout_s: float = 1.0
    ready_timeout_s: float = 120.0
    curve: bool = False
    """Also run ``decision_curve``: the decision pair over CURVE."""


CURVE_KIND = ("decision_curve", "decision_curve")


def kinds(options: LatencyOptions) -> tuple[tuple[str, str], ...]:
    """The pairs this run measures, in order."""
    return KINDS + ((CURVE_KIND,) if options.curve else ())


def curve_b2_config(workdir: Path, endpoint: str) -> Path:
    """Fresh keys under ``workdir/keys`` and a B2 config that serves CURVE with them."""
    from deploy import keys

    keys_dir = workdir / "keys"
    keys.generate(keys_dir, ("b1", "b2"))
    config = workdir / "b2-curve.toml"
    config.write_text(
        f'bind = "{endpoint}"\n\n[security]\nmode = "curve"\n'
        f'secret_key = "{keys_dir / "b2" / "b2.key_secret"}"\n'
        f'authorized_dir = "{keys_dir / "b2" / "authorized"}"\n'
    )
    return config


def _server_argv(kind: str, workdir: Path) -> list[str]:
    """argv of the server of ``kind``. Each binds a port the kernel picks and names it in its
    READY line: a port probed free beforehand can be taken while the server starts."""
    if kind == "decision":
        return procs.python_module("avoider_b2", "--bind", ANY_LOOPBACK_PORT, "--plaintext")
    if kind == "decision_curve":
        config = curve_b2_config(workdir, ANY_LOOPBACK_PORT)
        return procs.python_module("avoider_b2", "--config", str(config))
    return procs.python_module("bench.echo", kind)


def run_pair(kind: str, plan: procs.PinPlan, options: LatencyOptions, workdir: Path) -> dict:
    """Start the server, run the client against it, stop both; the client's raw results plus
    the server's footprint."""
    argv = _server_argv(kind, workdir)
    log = workdir / f"{kind}-server.log"
    server = procs.spawn(argv, log_path=log, cpus=plan.server)
    try:
        ready_s, line = procs.wait_ready(server, log, timeout_s=options.ready_timeout_s)
        ready_cpu_s = cpu_s_of(server.pid)
        # B2 says "READY bind=ENDPOINT ...", the echo servers "READY ENDPOINT".
        endpoint = ready_endpoint(line) or line.split("READY", 1)[1].split()[0]
        client_log = workdir / f"{kind}-client.log"
        client = procs.spawn(
            procs.python_module(
                "bench.client",
                kind,
                endpoint,
                "--rate",
                repr(options.rate_hz),
                "--seconds",
                repr(options.seconds),
                "--closed-seconds",
                repr(options.closed_seconds),
                "--warmup",
                str(options.warmup),
                "--timeout",
                repr(options.timeout_s),
                *(("--keys", str(workdir / "keys")) if kind == "decision_curve" else ()),
            ),
            log_path=client_log,
            cpus=plan.client,
            stdout=subprocess.PIPE,
        )
        budget_s = options.warmup * options.timeout_s + options.seconds * 2 + 60.0
        try:
            out, _ = client.communicate(timeout=budget_s + options.closed_seconds)
        except subprocess.TimeoutExpired:
            client.kill()
            client.communicate()
            raise procs.ChildError(f"{kind} client ran over {budget_s:g} s") from None
        if client.returncode != 0:
            raise procs.ChildError(
                f"{kind} client exited with {client.returncode}:\n{procs.log_tail(client_log)}"
            )
        result = json.loads(out)
    finally:
        usage = procs.stop(server)
    result["server_ready_s"] = ready_s
    result["server_peak_rss_mb"] = usage.peak_rss_mb
    result["server_cpu_s"] = usage.cpu_s
    # What the server spent while the client ran, start-up (and B2's warm-up) left out.
    result["server_run_cpu_s"] = usage.cpu_s - ready_cpu_s
    return result


def cpu_s_of(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far, every thread."""
    times = psutil.Process(pid).cpu_times()
    return float(times.user + times.system)


def cpu_per_cycle_us(raw: dict) -> tuple[float, float]:
    """(client, server) CPU microseconds per cycle over the client's whole run (warm-up, open
    and closed loop), every thread of each process: the software's own cost of a cycle, which
    a loaded machine's scheduling delays do not inflate the way they inflate latencies."""
    cycles = raw.get("all_cycles") or 0
    if not cycles:
        return math.nan, math.nan
    return raw["client_cpu_s"] / cycles * 1e6, raw["server_run_cpu_s"] / cycles * 1e6


def section(raw: dict, options: LatencyOptions) -> dict:
    """One JSON section: the statistics first, then the counts and the closed-loop figure."""
    out: dict[str, object] = dict(stats.latency_stats(raw["latencies_ns"]))
    closed_answered = raw["closed_cycles"] - raw["closed_timeouts"]
    elapsed_ns = raw["closed_elapsed_ns"]
    out.update(
        {
            "cycles": raw["cycles"],
            "timeouts": raw["timeouts"],
            "late_starts": raw["late_starts"],
            "rate_hz": options.rate_hz,
            "seconds": options.seconds,
            "closed_loop_cycles_per_s": closed_answered * 1e9 / elapsed_ns if elapsed_ns else 0.0,
            "closed_loop_cycles": raw["closed_cycles"],
            "closed_loop_timeouts": raw["closed_timeouts"],
            "payload_bytes": raw["payload_bytes"],
            "server_peak_rss_mb": raw["server_peak_rss_mb"],
            "client_cpus": raw["client_cpus"],
            "client_cpu_per_cycle_us": cpu_per_cycle_us(raw)[0],
            "server_cpu_per_cycle_us": cpu_per_cycle_us(raw)[1],
        }
    )
    if raw.get("modes"):
        out["modes"] = raw["modes"]
    if raw.get("send_ns"):
        out["b1_send_p50_us"] = stats.latency_stats(raw["send_ns"])["p50_us"]
    if raw.get("compute_us"):
        out["b2_compute_p50_us"] = stats.median(raw["compute_us"])
    return out


def run(options: LatencyOptions) -> dict:
    """All three pairs, the ratios and the context: the ``auh-bench latency`` JSON."""
    plan = procs.pin_plan(options.pin, os.sched_getaffinity(0))
    result: dict[str, object] = {}
    with tempfile.TemporaryDirectory(prefix="auh-bench-") as tmp:
        for name, kind in kinds(options):
            result[name] = section(run_pair(kind, plan, options, Path(tmp)), options)
    result["ratios"] = stats.floor_ratios(
        result["decision"],  # type: ignore[arg-type]
        result["raw_tcp"],  # type: ignore[arg-type]
        result["zmq_echo"],  # type: ignore[arg-type]
    )
    if options.curve:
        result["curve_overhead"] = curve_overhead(result)
    result["context"] = context.capture(plan.describe())
    return result


def curve_overhead(result: dict) -> dict[str, float]:
    """CURVE minus plaintext decision latency, from the same run (microseconds)."""
    plain, curve = result["decision"], result["decision_curve"]
    return {f"{key}_us": curve[f"{key}_us"] - plain[f"{key}_us"] for key in ("p50", "p90", "p99")}


def goals(result: dict) -> list[tuple[str, float, float, bool]]:
    """The latency goals as (name, measured us, limit us, met), all against the same run's
    zmq_echo: decision p50 within 1.5x its p50 and p99 within 2x its p99; then the long-term
    ones, p50 within its p50 + 40 us and p99.9 under 1 ms."""
    decision, zmq_echo = result["decision"], result["zmq_echo"]
    p50_ratio_limit = zmq_echo["p50_us"] * DECISION_P50_RATIO
    p99_ratio_limit = zmq_echo["p99_us"] * DECISION_P99_RATIO
    p50_limit = zmq_echo["p50_us"] + DECISION_P50_BUDGET_US
    return [
        (
            f"decision p50 <= {DECISION_P50_RATIO:g}x zmq_echo p50",
            decision["p50_us"],
            p50_ratio_limit,
            decision["p50_us"] <= p50_ratio_limit,
        ),
        (
            f"decision p99 <= {DECISION_P99_RATIO:g}x zmq_echo p99",
            decision["p99_us"],
            p99_ratio_limit,
            decision["p99_us"] <= p99_ratio_limit,
        ),
        (
            "long term: decision p50 <= zmq_echo p50 + 40 us",
            decision["p50_us"],
            p50_limit,
            decision["p50_us"] <= p50_limit,
        ),
        (
            "long term: decision p99.9 < 1000 us",
            decision["p999_us"],
            DECISION_P999_BUDGET_US,
            decision["p999_us"] < DECISION_P999_BUDGET_US,
        ),
    ]


def report(result: dict) -> str:
    """The human table of a latency result, with the ratios and the goals."""
    rows = []
    for name, _ in KINDS + ((CURVE_KIND,) if "decision_curve" in result else ()):
        s = result[name]
        rows.append(
            [
                name,
                s["n"],
                s["timeouts"],
                s["p50_us"],
                s["p90_us"],
                s["p99_us"],
                s["p999_us"],
                s["max_us"],
                s["closed_loop_cycles_per_s"],
                s.get("client_cpu_per_cycle_us", math.nan),
                s.get("server_cpu_per_cycle_us", math.nan),
            ]
        )
    head = [
        "",
        "n",
        "lost",
        "p50 us",
        "p90 us",
        "p99 us",
        "p99.9 us",
        "max us",
        "closed c/s",
        "client CPU us/c",
        "server CPU us/c",
    ]
    ctx = result["context"]
    pin = ctx["pinning"]
    decision = result["decision"]
    goal_rows = [[name, measured, limit, met] for name, measured, limit, met in goals(result)]
    lines = [
        f"latency, open loop at {decision['rate_hz']:g} Hz for {decision['seconds']:g} s per pair, "
        f"payload {decision['payload_bytes']} B, pin {pin['mode']} "
        f"(server {pin['server_cpus']}, client {pin['client_cpus']})",
        render(head, rows),
        f"decision p50 parts: B1 builds, encodes and queues RANGES + DECIDE in "
        f"{decision.get('b1_send_p50_us', math.nan):.1f} us; B2's stages 1-4 take "
        f"{decision.get('b2_compute_p50_us', math.nan):.1f} us",
        *(
            [
                f"CURVE overhead on the decision (decision_curve - decision, same run): p50 "
                f"{result['curve_overhead']['p50_us']:+.1f} us, p99 "
                f"{result['curve_overhead']['p99_us']:+.1f} us"
            ]
            if "curve_overhead" in result
            else []
        ),
        "",
        render(["ratio", "value"], [[k, v] for k, v in result["ratios"].items()], digits=2),
        "",
        render(["goal", "measured us", "limit us", "met"], goal_rows),
        f"machine: {ctx['cpu_model']}, {ctx['cpu_count']} CPUs"
        f"{' (virtual machine)' if ctx['virtualized'] else ''}, Python {ctx['python']}, "
        f"pyzmq {ctx['versions']['pyzmq']} / libzmq {ctx['versions']['libzmq']}",
    ]
    return "\n".join(lines)
