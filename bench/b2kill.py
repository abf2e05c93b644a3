"""B2 killed (SIGKILL) during an avoidance, in a full SIL run, and what B1 did about it.

A trial flies ``paper-p2p`` through :func:`sim.sil.run_mission` in this process with B1 at debug
level. A hook on the supervisor's log lines counts B1's avoidance events (``decision seq=...``
and ``mode ... -> avoid``) and SIGKILLs B2 right after the k-th one; the supervisor restarts B2
on the same port, as systemd's ``Restart=on-failure`` would. The hook stamps, in wall time from
the kill, B1's first ``hold`` step and its next acted-on HEADING (its next ``decision`` line);
the telemetry gives the same moments in simulated control steps.

In lockstep B1 runs ahead of the line the hook reacts to, so B1's simulated time at the kill is
only bounded from below: by the latest B1 line seen before the kill and by the last DECIDE that
B2 answered (B2 was alive when B1 was there). Step counts from the kill are therefore upper
bounds. Wall times are measured where the hook sees the lines (a pipe and a queue after B1
writes them).

What the hold measures is lockstep's rule, since the trials fly in lockstep (in real time one
trial of paper-p2p would take four minutes): the simulation waits for B2, so B1 holds when it
learns that B2 died, not at the 500 ms wall-clock deadline that real time and the boards keep
(its unit tests are in ``tests/controller_b1/test_control_loop.py``). B1 learns it at once when
the connection drops while it waits for an answer; when the kill falls while it flies between
decisions, its next DECIDE waits for the restarted B2, which answers ``no_session``.

``auh-bench b2kill [--trials N] [--seed S] [--json FILE]`` runs the trials and prints a table of
every trial with the median and maximum of each figure; the fault test
(``tests/faults/test_b2_kill.py``) flies the same trials and checks them.
"""

from __future__ import annotations

import dataclasses
import io
import os
import re
import signal
import statistics
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import psutil

from bench.table import render
from sim import report as sim_report
from sim import sil

SCENARIO = "paper-p2p"
"""The shortest paper scenario with an avoidance (about 1 s of wall time in lockstep)."""
TRIALS = 10
SEED = 20260812
FIRST_EVENT = 1
LAST_EVENT = 12
"""The kill comes after one of these avoidance events. paper-p2p has 16 (8 decisions, each
followed by a ``-> avoid``); after the 12th at least two DECIDEs remain, so B1 meets the dead
B2 during the avoidance even when it has run ahead of its log."""
RUN_TIMEOUT_S = 120.0
"""Wall seconds one trial may take before the orchestrator stops it (a trial takes a few)."""

EVENT = re.compile(r"^auh-b1 DEBUG (?:decision seq=\d+|mode \S+ -> avoid )")
HOLD = re.compile(r"^auh-b1 DEBUG mode \S+ -> hold t_s=(\d+(?:\.\d*)?)")
DECISION = re.compile(r"^auh-b1 DEBUG decision seq=(\d+) answer=(\S+) mode=(\S+)")
# The DECIDE in flight at the kill is given up: in lockstep mostly at once, when the connection
# to the dead B2 drops, else at the wall-clock stall limit; in real time at the 500 ms deadline;
# or (a new B2 up first) it is refused with no_session. Each holds the vehicle.
TIMED_OUT = re.compile(
    r"^auh-b1 WARNING (?:no fresh HEADING for DECIDE (\d+) within \d+ ms[^:]*"
    r"|no HEADING for DECIDE (\d+) in .*"
    r"|the connection to B2 dropped: DECIDE (\d+) lost[^:]*"
    r"|B2 refused DECIDE (\d+): no_session): holding$"
)
WELCOMED = "auh-b1 INFO B2 welcomed us at "
LOST = "auh-b1 WARNING B2 lost our session (restarted?): handshaking again"
RESWEEP = re.compile(r"^auh-b1 DEBUG mode hold -> sweep t_s=(\d+(?:\.\d*)?)")
T_S = re.compile(r"\bt_s=(\d+(?:\.\d*)?)")


def kill_moments(trials: int = TRIALS, seed: int = SEED) -> list[int]:
    """The seeded avoidance event (1-based) after which each trial kills B2."""
    rng = np.random.default_rng(seed)
    return [int(k) for k in rng.integers(FIRST_EVENT, LAST_EVENT + 1, size=trials)]


@dataclass
class Seen:
    """One log line as the hook saw it: wall seconds since the kill (negative before it)."""

    after_kill_s: float
    child: str
    line: str


@dataclass
class KillRun:
    """One trial: the kill, every line seen, and the run's report and telemetry."""

    kill_after: int
    out_dir: Path
    killed_pid: int | None = None
    kill_mono_s: float | None = None
    trigger: str = ""
    lines: list[Seen] = field(default_factory=list)
    built: dict = field(default_factory=dict)
    pids: list[int] = field(default_factory=list)

    def after_kill(self, child: str = "b1") -> list[Seen]:
        return [s for s in self.lines if s.child == child and s.after_kill_s >= 0.0]

    def before_kill(self, child: str = "b1") -> list[Seen]:
        return [s for s in self.lines if s.child == child and s.after_kill_s < 0.0]

    def first(self, pattern: re.Pattern[str] | str, child: str = "b1") -> Seen | None:
        for seen in self.after_kill(child):
            if (
                pattern.search(seen.line)
                if isinstance(pattern, re.Pattern)
                else pattern in seen.line
            ):
                return seen
        return None


def fly_with_b2_kill(out_dir: Path, kill_after: int) -> KillRun:
    """Fly one SIL mission, SIGKILLing B2 right after B1's ``kill_after``-th avoidance event.

    Raises :class:`sim.sil.SilError` when the run fails; both children are stopped either way.
    """
    run = KillRun(kill_after, out_dir)
    events = 0
    before: list[tuple[float, str, str]] = []

    def hook(sup: sil.Supervisor, child: str, line: str) -> None:
        nonlocal events
        now_s = time.monotonic()
        run.pids = sup.b1.pids + sup.b2.pids
        if run.kill_mono_s is not None:
            run.lines.append(Seen(now_s - run.kill_mono_s, child, line))
            return
        before.append((now_s, child, line))
        if child != "b1" or not EVENT.search(line):
            return
        events += 1
        if events == kill_after and sup.b2.pid is not None:
            run.killed_pid = sup.b2.pid
            run.trigger = line
            run.kill_mono_s = time.monotonic()
            os.kill(sup.b2.pid, signal.SIGKILL)

    options = sil.RunOptions(
        scenario=SCENARIO,
        out_dir=out_dir,
        log_level="debug",
        timeout_s=RUN_TIMEOUT_S,
        plots=False,
    )
    try:
        run.built = sil.run_mission(options, sil.Display(io.StringIO(), tty=False), hook)
    finally:
        killed_at = run.kill_mono_s if run.kill_mono_s is not None else time.monotonic()
        run.lines[:0] = [Seen(t - killed_at, c, text) for t, c, text in before]
    return run


def left_behind(pids: list[int]) -> list[str]:
    """Which of the run's B1 and B2 processes still exist (zombies excepted)."""
    alive = []
    for pid in pids:
        try:
            process = psutil.Process(pid)
            if process.status() != psutil.STATUS_ZOMBIE:
                alive.append(f"{pid}: {' '.join(process.cmdline())}")
        except psutil.NoSuchProcess:
            continue
    return alive


@dataclass(frozen=True)
class Figures:
    """What one trial measured. Wall seconds from the kill; steps from B1's earliest possible
    simulated time at the kill (so upper bounds), in control periods."""

    kill_after: int
    kill_t_s: float
    hold_t_s: float
    hold_wall_s: float
    hold_steps: int
    b2_ready_wall_s: float
    welcome_wall_s: float
    recovery_t_s: float
    recovery_wall_s: float
    recovery_steps: int
    recovery_answer: str
    timed_out_seq: int
    recovery_seq: int


def _decision_times(decisions: sim_report.Decisions) -> dict[int, float]:
    return {int(s): float(t) for s, t in zip(decisions.seq, decisions.t_s, strict=True)}


def kill_time_bound_s(run: KillRun, decisions: sim_report.Decisions, hold_t_s: float) -> float:
    """B1's simulated time at the kill, from below: the latest time named by a B1 line seen
    before the kill, or by the last DECIDE B2 answered before B1 held."""
    times = _decision_times(decisions)
    bound = 0.0
    for seen in run.before_kill("b1"):
        found = DECISION.search(seen.line)
        if found is not None:
            bound = max(bound, times.get(int(found.group(1)), 0.0))
            continue
        found = T_S.search(seen.line)
        if found is not None:
            bound = max(bound, float(found.group(1)))
    answered = [
        float(t)
        for t, m in zip(decisions.t_s, decisions.mode, strict=True)
        if m != "timeout" and t < hold_t_s
    ]
    return max([bound, *answered])


def steps_between(trajectory: sim_report.Trajectory, after_t_s: float, until_t_s: float) -> int:
    """Control steps B1 took after ``after_t_s`` up to and including ``until_t_s``."""
    t = trajectory.t_s
    return int(np.count_nonzero((t > after_t_s + 1e-6) & (t <= until_t_s + 1e-6)))


def measure(run: KillRun) -> Figures:
    """The hold and the recovery of one finished trial (raises AssertionError naming what is
    missing, with the trial's kill moment)."""
    where = f"kill after avoidance event {run.kill_after} ({run.trigger!r})"
    hold = run.first(HOLD)
    assert hold is not None, f"{where}: B1 never held after the kill"
    timed_out = run.first(TIMED_OUT)
    assert timed_out is not None, f"{where}: no DECIDE timed out after the kill"
    decided = [
        s
        for s in run.after_kill("b1")
        if DECISION.search(s.line) and s.after_kill_s > hold.after_kill_s
    ]
    assert decided, f"{where}: B1 never acted on a HEADING again"
    recovery = decided[0]
    found = DECISION.search(recovery.line)
    assert found is not None
    ready = [s for s in run.after_kill("b2") if sil.READY_MARK in s.line]
    assert ready, f"{where}: the restarted B2 never said READY"
    welcome = [s for s in run.after_kill("b1") if WELCOMED in s.line]
    assert welcome, f"{where}: B1 was never welcomed again"

    decisions = sim_report.read_decisions(run.out_dir / "decisions.csv")
    trajectory = sim_report.read_trajectory(run.out_dir / "trajectory.csv")
    times = _decision_times(decisions)
    hold_match = HOLD.search(hold.line)
    assert hold_match is not None
    hold_t_s = float(hold_match.group(1))
    kill_t_s = kill_time_bound_s(run, decisions, hold_t_s)
    recovery_seq = int(found.group(1))
    recovery_t_s = times[recovery_seq]
    timed_match = TIMED_OUT.search(timed_out.line)
    assert timed_match is not None
    return Figures(
        kill_after=run.kill_after,
        kill_t_s=kill_t_s,
        hold_t_s=hold_t_s,
        hold_wall_s=hold.after_kill_s,
        hold_steps=steps_between(trajectory, kill_t_s, hold_t_s),
        b2_ready_wall_s=ready[0].after_kill_s,
        welcome_wall_s=welcome[0].after_kill_s,
        recovery_t_s=recovery_t_s,
        recovery_wall_s=recovery.after_kill_s,
        recovery_steps=steps_between(trajectory, kill_t_s, recovery_t_s),
        recovery_answer=found.group(2),
        timed_out_seq=int(next(seq for seq in timed_match.groups() if seq is not None)),
        recovery_seq=recovery_seq,
    )


def describe(trial: int, figures: Figures) -> str:
    """One line per trial for the record."""
    f = figures
    return (
        f"trial={trial} kill_after={f.kill_after} kill_t_s>={f.kill_t_s:.1f} "
        f"hold_wall_ms={f.hold_wall_s * 1e3:.0f} hold_steps<={f.hold_steps} "
        f"b2_ready_ms={f.b2_ready_wall_s * 1e3:.0f} welcome_ms={f.welcome_wall_s * 1e3:.0f} "
        f"recovery_wall_ms={f.recovery_wall_s * 1e3:.0f} recovery_steps<={f.recovery_steps} "
        f"answer={f.recovery_answer}"
    )


SUMMARY_FIGURES: tuple[tuple[str, float, str], ...] = (
    ("hold_wall_s", 1e3, "ms"),
    ("hold_steps", 1, "steps"),
    ("b2_ready_wall_s", 1e3, "ms"),
    ("welcome_wall_s", 1e3, "ms"),
    ("recovery_wall_s", 1e3, "ms"),
    ("recovery_steps", 1, "steps"),
)
"""The figures summarised over the trials: name, scale to the unit, unit."""


def summarize(all_figures: list[Figures]) -> str:
    """Median and maximum of the hold and recovery figures over the trials."""
    lines = []
    for name, scale, unit in SUMMARY_FIGURES:
        values = [getattr(f, name) * scale for f in all_figures]
        lines.append(
            f"{name}: median {statistics.median(values):.0f} {unit}, max {max(values):.0f} {unit}"
        )
    return "\n".join(lines)


def run(
    trials: int = TRIALS, seed: int = SEED, progress: Callable[[str], None] | None = None
) -> dict:
    """Fly ``trials`` seeded trials and measure each: the ``auh-bench b2kill`` JSON.
    ``progress`` gets each trial's :func:`describe` line as it finishes (a trial takes seconds)."""
    per_trial = []
    with tempfile.TemporaryDirectory(prefix="b2kill-") as scratch:
        for trial, kill_after in enumerate(kill_moments(trials, seed)):
            flown = fly_with_b2_kill(Path(scratch) / f"trial{trial}", kill_after)
            figures = measure(flown)
            completed, collisions = flown.built["completed"], flown.built["collisions"]
            if progress is not None:
                outcome = f"completed={completed} collisions={collisions}"
                progress(f"{describe(trial, figures)} {outcome}")
            per_trial.append(
                {
                    "trial": trial,
                    **dataclasses.asdict(figures),
                    "completed": completed,
                    "collisions": collisions,
                }
            )
    return {"scenario": SCENARIO, "trials": trials, "seed": seed, "per_trial": per_trial}


def report(result: dict) -> str:
    """The human table of a b2kill result: every trial, then the median and maximum."""
    rows = [
        [
            t["trial"],
            t["kill_after"],
            f"{t['kill_t_s']:.1f}",
            t["hold_wall_s"] * 1e3,
            t["hold_steps"],
            t["b2_ready_wall_s"] * 1e3,
            t["welcome_wall_s"] * 1e3,
            t["recovery_wall_s"] * 1e3,
            t["recovery_steps"],
            t["recovery_answer"],
            t["completed"],
            t["collisions"],
        ]
        for t in result["per_trial"]
    ]
    head = ["trial", "kill after", "kill t_s >=", "hold ms", "hold steps <=", "B2 ready ms"]
    head += ["welcome ms", "recovery ms", "recovery steps <=", "answer", "completed"]
    head += ["collisions"]
    fields = {f.name for f in dataclasses.fields(Figures)}
    figures = [Figures(**{k: v for k, v in t.items() if k in fields}) for t in result["per_trial"]]
    return "\n".join(
        [
            f"b2kill: {result['trials']} trials of {result['scenario']} (seed {result['seed']}), "
            "B2 SIGKILLed after a seeded avoidance event; wall times from the kill, steps "
            "from B1's earliest possible time at the kill",
            render(head, rows, digits=0),
            "",
            summarize(figures) if figures else "no trials",
        ]
    )
