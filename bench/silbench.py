"""``auh-bench sil``: a whole SIL mission's real-time factor, B2's start-up, and the footprints.

* Real-time factor: ``auh-sil run SCENARIO`` flies the mission; the simulated mission time from
  its ``report.json`` is divided by the wall time of B1's control loop alone, from B1's READY
  line to its ``done`` line in ``b1.log``. Process start-up is counted separately: B1's as
  ``b1_startup_s``, the rest of the wall time ``auh-sil`` reports for B1 (start to READY, and
  the moment from ``done`` to exit), and B2's as the start-up figures below.
* Start-up: ``auh-b2`` from spawn to READY, first with an empty numba cache (cold: every kernel
  is compiled), then again on the cache that run left (warm, the median of a few runs).
* Footprint: the peak RSS (the kernel's high-water mark, VmHWM) and CPU seconds of the B1 and B2
  processes of the mission, sampled while they run; B1 alone (:mod:`.b1alone`) from ``os.wait4``.
* Control step: ``cpu_per_step_us`` as B1 measured it inside its process (``mission.json``).
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil

from bench import context, procs, stats
from bench.memory import status_kib
from bench.table import render
from sim.supervisor import ANY_LOOPBACK_PORT, ready_endpoint

SIL_KEYS = (
    "scenario",
    "realtime_factor",
    "startup_cold_s",
    "startup_warm_s",
    "b1_peak_rss_mb",
    "b1_alone_peak_rss_mb",
    "b2_peak_rss_mb",
    "b1_cpu_per_step_us",
)
"""The keys the benchmark promises, in this order, before the extra detail."""

REALTIME_GOAL = 300.0
"""Goal: a paper-case2 mission at least 300x faster than real time, start-up not counted."""
WARM_READY_GOAL_S = 1.5
"""Goal: a warm-cache B2 ready in under 1.5 s."""
B1_ALONE_RSS_GOAL_MB = 25.0
"""Goal: B1 alone, connected and looping, under 25 MB peak RSS."""

SAMPLE_PERIOD_S = 0.02
"""How often the mission's processes are sampled: 20 ms, so the loop's end is timed to a few
tenths of a percent of a mission that takes seconds."""

_B1_READY = re.compile(r"\bREADY\b")
_B1_DONE = re.compile(r"\bdone completed=")


@dataclass(frozen=True)
class SilOptions:
    """What to fly and how long B1 alone loops."""

    scenario: str = "paper-case2"
    alone_seconds: float = 5.0
    warm_runs: int = 3
    mission_timeout_s: float = 1800.0
    ready_timeout_s: float = 600.0


def role_of(cmdline: list[str]) -> str | None:
    """``"b1"`` for a B1 process (``-m controller_b1`` or ``auh-b1``), ``"b2"`` for B2, else
    None (the orchestrator itself, the shell, anything else)."""
    for index, arg in enumerate(cmdline):
        name = os.path.basename(arg)
        module = cmdline[index + 1] if arg == "-m" and index + 1 < len(cmdline) else ""
        if name == "auh-b1" or module.startswith("controller_b1"):
            return "b1"
        if name == "auh-b2" or module.startswith("avoider_b2"):
            return "b2"
    return None


def vm_hwm_mb(status_text: str) -> float | None:
    """Peak resident set size (``VmHWM``, kB) from the text of ``/proc/PID/status``, in MiB."""
    kib = status_kib(status_text, ("VmHWM",)).get("VmHWM")
    return None if kib is None else kib / 1024.0


@dataclass
class RoleUsage:
    """The processes of one role seen so far: peak RSS over all of them, last CPU of each."""

    peak_rss_mb: float = 0.0
    cpu_s_by_pid: dict[int, float] = field(default_factory=dict)

    @property
    def cpu_s(self) -> float:
        return sum(self.cpu_s_by_pid.values())

    def sample(self, pid: int, rss_mb: float | None, cpu_s: float) -> None:
        if rss_mb is not None:
            self.peak_rss_mb = max(self.peak_rss_mb, rss_mb)
        self.cpu_s_by_pid[pid] = max(cpu_s, self.cpu_s_by_pid.get(pid, 0.0))


@dataclass
class LogMarks:
    """When B1's READY and ``done`` lines first showed in its log (monotonic seconds)."""

    ready_s: float | None = None
    done_s: float | None = None
    _offset: int = 0

    def scan(self, log_path: Path, now_s: float) -> None:
        """Read what the log gained since the last scan and stamp the marks found in it."""
        try:
            with open(log_path, "rb") as handle:
                handle.seek(self._offset)
                text = handle.read()
        except OSError:
            return
        complete = text.rfind(b"\n") + 1
        self._offset += complete
        for line in text[:complete].decode("utf-8", errors="replace").splitlines():
            if self.ready_s is None and _B1_READY.search(line):
                self.ready_s = now_s
            if self.done_s is None and _B1_DONE.search(line):
                self.done_s = now_s


def _sample(parent: psutil.Process, usage: dict[str, RoleUsage]) -> None:
    try:
        children = parent.children(recursive=True)
    except psutil.Error:
        return
    for child in children:
        try:
            role = role_of(child.cmdline())
            if role is None:
                continue
            rss = vm_hwm_mb(Path(f"/proc/{child.pid}/status").read_text())
            times = child.cpu_times()
        except (psutil.Error, OSError):
            continue
        usage[role].sample(child.pid, rss, times.user + times.system)


def b2_startup_s(cache_dir: Path, workdir: Path, label: str, timeout_s: float) -> float:
    """Seconds from spawning ``auh-b2`` to its READY line with numba's cache in ``cache_dir``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    log = workdir / f"b2-{label}.log"
    started = time.perf_counter()
    b2 = procs.spawn(
        procs.python_module("avoider_b2", "--bind", ANY_LOOPBACK_PORT, "--plaintext"),
        log_path=log,
        env=env,
    )
    try:
        procs.wait_ready(b2, log, timeout_s=timeout_s)
        ready_s = time.perf_counter() - started
    finally:
        procs.stop(b2)
    return ready_s


def b1_alone(workdir: Path, seconds: float, timeout_s: float) -> dict[str, object]:
    """B1's modules against a real B2 for ``seconds``, without the sim: its peak RSS and what
    it loaded."""
    b2_log = workdir / "b2-alone.log"
    b2 = procs.spawn(
        procs.python_module("avoider_b2", "--bind", ANY_LOOPBACK_PORT, "--plaintext"),
        log_path=b2_log,
    )
    try:
        _, ready = procs.wait_ready(b2, b2_log, timeout_s=timeout_s)
        endpoint = ready_endpoint(ready)
        if endpoint is None:
            raise procs.ChildError(f"B2's READY line names no endpoint: {ready!r}")
        b1_log = workdir / "b1-alone.log"
        b1 = procs.spawn(
            procs.python_module("bench.b1alone", endpoint, "--seconds", repr(seconds)),
            log_path=b1_log,
            stdout=subprocess.PIPE,
        )
        assert b1.stdout is not None
        out = b1.stdout.read()
        b1.stdout.close()
        usage = procs.reap(b1, timeout_s=seconds + 60.0)
        if usage.returncode != 0:
            raise procs.ChildError(
                f"B1 alone exited with {usage.returncode}:\n{procs.log_tail(b1_log)}"
            )
    finally:
        procs.stop(b2)
    result = json.loads(out)
    result["peak_rss_mb"] = usage.peak_rss_mb
    result["cpu_s"] = usage.cpu_s
    # The loop's own CPU, every thread of the process (the link's I/O thread too).
    cycles = int(result.get("cycles") or 0)
    result["cpu_per_cycle_us"] = result["loop_cpu_s"] / cycles * 1e6 if cycles else math.nan
    return result


def mission(scenario: str, out_dir: Path, timeout_s: float) -> dict[str, object]:
    """Fly ``scenario`` with ``auh-sil run`` and watch it: B1's loop wall time from its log,
    both processes' peak RSS and CPU, then the report and B1's mission summary."""
    argv = procs.python_module("sim.sil", "run", scenario, "--out", str(out_dir), "--no-plots")
    log = out_dir.parent / f"{out_dir.name}-sil.log"
    usage = {"b1": RoleUsage(), "b2": RoleUsage()}
    marks = LogMarks()
    started = time.monotonic()
    sil = procs.spawn(argv, log_path=log)
    try:
        parent = psutil.Process(sil.pid)
        while not procs.exited(sil):
            _sample(parent, usage)
            marks.scan(out_dir / "b1.log", time.monotonic())
            if time.monotonic() - started > timeout_s:
                raise procs.ChildError(f"auh-sil ran over {timeout_s:g} s")
            time.sleep(SAMPLE_PERIOD_S)
    finally:
        sil_usage = procs.stop(sil)
    marks.scan(out_dir / "b1.log", time.monotonic())
    if sil_usage.returncode != 0:
        raise procs.ChildError(
            f"auh-sil run {scenario} exited with {sil_usage.returncode}:\n{procs.log_tail(log)}"
        )
    if marks.ready_s is None or marks.done_s is None:
        raise procs.ChildError(f"b1.log of the mission has no READY or no done line in {out_dir}")
    report = json.loads((out_dir / "report.json").read_text(encoding="utf-8"))
    summary = json.loads((out_dir / "mission.json").read_text(encoding="utf-8"))
    loop_wall_s = marks.done_s - marks.ready_s
    return {
        "mission_time_s": float(report["mission_time_s"]),
        "sil_wall_s": float(report["wall_s"]),
        "loop_wall_s": loop_wall_s,
        "b1_startup_s": float(report["wall_s"]) - loop_wall_s,
        "completed": report.get("completed"),
        "b1_cpu_per_step_us": summary.get("cpu_per_step_us"),
        "b1_steps": summary.get("steps"),
        "b1_peak_rss_mb": usage["b1"].peak_rss_mb or math.nan,
        "b1_cpu_s": usage["b1"].cpu_s,
        "b2_peak_rss_mb": usage["b2"].peak_rss_mb or math.nan,
        "b2_cpu_s": usage["b2"].cpu_s,
        "b2_processes": len(usage["b2"].cpu_s_by_pid),
    }


def run(
    scenario: str = "paper-case2", *, alone_seconds: float = 5.0, options: SilOptions | None = None
) -> dict:
    """The ``auh-bench sil`` JSON: the promised keys first, then the detail and the context."""
    options = options or SilOptions(scenario=scenario, alone_seconds=alone_seconds)
    with tempfile.TemporaryDirectory(prefix="auh-bench-sil-") as tmp:
        workdir = Path(tmp)
        cache = workdir / "numba-cache"
        cache.mkdir()
        cold_s = b2_startup_s(cache, workdir, "cold", options.ready_timeout_s)
        warm = [
            b2_startup_s(cache, workdir, f"warm{i}", options.ready_timeout_s)
            for i in range(options.warm_runs)
        ]
        alone = b1_alone(workdir, options.alone_seconds, options.ready_timeout_s)
        flown = mission(options.scenario, workdir / "mission", options.mission_timeout_s)
    result: dict[str, object] = {
        "scenario": options.scenario,
        "realtime_factor": stats.ratio(flown["mission_time_s"], flown["loop_wall_s"]),
        "startup_cold_s": cold_s,
        "startup_warm_s": stats.median(warm),
        "b1_peak_rss_mb": flown["b1_peak_rss_mb"],
        "b1_alone_peak_rss_mb": alone["peak_rss_mb"],
        "b2_peak_rss_mb": flown["b2_peak_rss_mb"],
        "b1_cpu_per_step_us": flown["b1_cpu_per_step_us"],
    }
    result.update(
        {
            "sim_backend_extra_rss_mb": flown["b1_peak_rss_mb"] - alone["peak_rss_mb"],
            "realtime_factor_with_startup": stats.ratio(
                flown["mission_time_s"], flown["sil_wall_s"]
            ),
            "startup_warm_runs_s": warm,
            "mission": flown,
            "b1_alone": alone,
            "context": context.capture(),
        }
    )
    return result


def goals(result: dict) -> list[tuple[str, object, object, bool]]:
    """The SIL goals as (name, measured, limit, met)."""
    rtf = result["realtime_factor"]
    warm = result["startup_warm_s"]
    alone = result["b1_alone_peak_rss_mb"]
    return [
        (
            f"realtime factor >= {REALTIME_GOAL:g} ({result['scenario']})",
            rtf,
            REALTIME_GOAL,
            rtf >= REALTIME_GOAL,
        ),
        (
            f"warm B2 ready < {WARM_READY_GOAL_S:g} s",
            warm,
            WARM_READY_GOAL_S,
            warm < WARM_READY_GOAL_S,
        ),
        (
            f"B1 alone peak RSS < {B1_ALONE_RSS_GOAL_MB:g} MB",
            alone,
            B1_ALONE_RSS_GOAL_MB,
            alone < B1_ALONE_RSS_GOAL_MB,
        ),
    ]


def report(result: dict) -> str:
    """The human table of a SIL result."""
    m = result["mission"]
    rows = [
        ["mission time, simulated s", m["mission_time_s"]],
        ["B1 loop wall s (start-up excluded)", m["loop_wall_s"]],
        ["realtime factor", result["realtime_factor"]],
        ["realtime factor with start-up", result["realtime_factor_with_startup"]],
        ["B1 start-up (and exit) s", m["b1_startup_s"]],
        ["B2 start-up, cold numba cache s", result["startup_cold_s"]],
        ["B2 start-up, warm numba cache s", result["startup_warm_s"]],
        ["B1 peak RSS MB (with the sim backend)", result["b1_peak_rss_mb"]],
        ["B1 alone peak RSS MB", result["b1_alone_peak_rss_mb"]],
        ["sim backend extra RSS MB", result["sim_backend_extra_rss_mb"]],
        ["B2 peak RSS MB", result["b2_peak_rss_mb"]],
        ["B1 CPU s / B2 CPU s", f"{m['b1_cpu_s']:.2f} / {m['b2_cpu_s']:.2f}"],
        ["B1 CPU per control step us", result["b1_cpu_per_step_us"]],
        [
            "B1 alone CPU per cycle us (RANGES(360) + DECIDE, at 10 Hz)",
            result["b1_alone"].get("cpu_per_cycle_us", math.nan),
        ],
    ]
    goal_rows = [[name, measured, limit, met] for name, measured, limit, met in goals(result)]
    ctx = result["context"]
    return "\n".join(
        [
            f"sil {result['scenario']}: completed={m['completed']}",
            render(["", "value"], rows, digits=2),
            "",
            render(["goal", "measured", "limit", "met"], goal_rows, digits=2),
            f"machine: {ctx['cpu_model']}, {ctx['cpu_count']} CPUs, Python {ctx['python']}",
        ]
    )
