"""B2 killed (SIGKILL) at a seeded moment of an avoidance, in ten full SIL runs of paper-p2p.

Each trial kills B2 right after B1's k-th avoidance event (k drawn from a seeded RNG, in the test
id) and checks that B1 holds at the DECIDE the dead B2 cannot answer, the supervisor restarts B2
on the same port, B1 handshakes again, sweeps afresh for the new B2's empty grid, acts on its
heading, and the mission completes with 0 collisions and no process left. Each trial prints its
hold and recovery figures (``pytest -rP`` shows them);
``auh-bench b2kill`` prints them with the median and maximum.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bench.b2kill import (
    LOST,
    RESWEEP,
    WELCOMED,
    Figures,
    KillRun,
    describe,
    fly_with_b2_kill,
    kill_moments,
    left_behind,
    measure,
)
from controller_b1.sweep import SweepConfig, fan
from sim import report
from sim.supervisor import READY_MARK

pytestmark = [pytest.mark.fault, pytest.mark.slow, pytest.mark.wallclock]

TRIALS = list(enumerate(kill_moments()))


def _rows_at(trajectory: report.Trajectory, t_s: float) -> np.ndarray:
    return np.flatnonzero(np.isclose(trajectory.t_s, t_s, atol=1e-6))


def _check_hold(run: KillRun, figures: Figures, where: str) -> None:
    """The first hold after the kill is the step where B1 gave up its DECIDE to the dead B2, and
    B1 stays in hold, hovering with no desired heading, until the new B2 welcomes it."""
    decisions = report.read_decisions(run.out_dir / "decisions.csv")
    trajectory = report.read_trajectory(run.out_dir / "trajectory.csv")
    by_seq = dict(zip(decisions.seq.astype(int).tolist(), decisions.mode, strict=True))
    assert by_seq.get(figures.timed_out_seq) in ("timeout", "refused"), where
    timed_out_t = float(decisions.t_s[decisions.seq == figures.timed_out_seq][0])
    assert timed_out_t == pytest.approx(figures.hold_t_s, abs=1e-6), where
    (hold_row,) = _rows_at(trajectory, figures.hold_t_s)
    assert trajectory.mode[hold_row] == "hold", where

    resweep = run.first(RESWEEP)
    assert resweep is not None, f"{where}: B1 did not sweep again after the new WELCOME"
    welcome = run.first(WELCOMED)
    assert welcome is not None and welcome.after_kill_s <= resweep.after_kill_s, where
    match = RESWEEP.search(resweep.line)
    assert match is not None
    resweep_t_s = float(match.group(1))
    held = slice(hold_row, int(_rows_at(trajectory, resweep_t_s)[0]))
    assert set(trajectory.mode[held]) == {"hold"}, where
    assert np.isnan(trajectory.desired_heading_deg[held]).all(), where
    assert float(np.ptp(trajectory.heading_deg[held])) <= 0.01, where


def _check_fresh_sweep(run: KillRun, figures: Figures, where: str) -> None:
    """Between the new WELCOME and the first decision of the new B2, B1 only sweeps: at least
    one full fan of pings for the new, empty grid, and the decision is acted on at once."""
    trajectory = report.read_trajectory(run.out_dir / "trajectory.csv")
    resweep = run.first(RESWEEP)
    assert resweep is not None
    match = RESWEEP.search(resweep.line)
    assert match is not None
    start = int(_rows_at(trajectory, float(match.group(1)))[0])
    (decided,) = _rows_at(trajectory, figures.recovery_t_s)
    sweeping = trajectory.mode[start:decided]
    assert set(sweeping) == {"sweep"}, where
    config = SweepConfig()
    one_fan = len(fan(0.0, config.half_width_deg, config.angle_step_deg))
    assert len(sweeping) >= one_fan, where
    decisions = report.read_decisions(run.out_dir / "decisions.csv")
    answer_deg = float(decisions.answer_heading_deg[decisions.seq == figures.recovery_seq][0])
    if figures.recovery_answer == "none":
        assert math.isnan(answer_deg), where
        assert trajectory.mode[decided] == "blocked", where
    else:
        # The log line prints one decimal: 1.75 deg reads "1.8", 0.05 and a hair away.
        assert answer_deg == pytest.approx(float(figures.recovery_answer), abs=0.05 + 1e-9), where
        assert trajectory.mode[decided] == "avoid", where
        assert trajectory.desired_heading_deg[decided] == pytest.approx(answer_deg, abs=0.01), where


@pytest.mark.parametrize(
    ("trial", "kill_after"), TRIALS, ids=[f"trial{i}-after-event{k}" for i, k in TRIALS]
)
def test_a_killed_b2_is_restarted_and_b1_recovers_without_collision(
    tmp_path: Path, trial: int, kill_after: int
) -> None:
    """GIVEN paper-p2p flown by auh-sil's supervisor with B1 at debug level
    WHEN B2 is SIGKILLed right after B1's ``kill_after``-th avoidance event
    THEN B1 holds at the step where its DECIDE to the dead B2 expired, hovering until the
    restarted B2 (one restart, READY on the same port, a new HELLO) welcomes it again; it then
    sweeps a full fan for the new grid before acting on the new B2's heading; the mission
    completes with 0 collisions, and no B1 or B2 process is left."""
    where = f"trial {trial}: kill after avoidance event {kill_after}"
    run = fly_with_b2_kill(tmp_path, kill_after)
    assert run.killed_pid is not None, f"{where}: B1 logged fewer events; B2 was never killed"
    where = f"{where} ({run.trigger!r})"
    assert left_behind(run.pids) == [], where
    assert run.built["completed"] is True, where
    assert run.built["collisions"] == 0, where
    assert run.built["b2_restarts"] == 1, where
    assert run.built["holds"] >= 1, where

    figures = measure(run)
    print(describe(trial, figures))
    _check_hold(run, figures, where)
    _check_fresh_sweep(run, figures, where)

    b1_log = (tmp_path / "b1.log").read_text()
    assert b1_log.count(WELCOMED) == 2, where
    assert LOST in b1_log, where
    b2_log = (tmp_path / "b2.log").read_text()
    lives = b2_log.split(READY_MARK)
    assert len(lives) == 3, where
    assert "HELLO name='auh-b1'" in lives[2], f"{where}: the new B2 never got a HELLO"
    assert figures.recovery_seq > figures.timed_out_seq, where
