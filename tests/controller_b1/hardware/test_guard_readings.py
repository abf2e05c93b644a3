"""The pure rules: what a reading means, when the sounder is faulty, and the guard's verdicts."""

from __future__ import annotations

from controller_b1.hardware.guard import FLY, HOLD, SILENT, AutopilotStatus, Guard
from controller_b1.hardware.readings import SonarHealth, backoff_s, echo_range_m


def test_a_reading_at_the_threshold_is_an_echo_and_just_below_is_not() -> None:
    assert echo_range_m(7500, 50, 50, 15.0) == 7.5
    assert echo_range_m(7500, 49, 50, 15.0) is None


def test_out_of_range_and_zero_distance_are_no_echo() -> None:
    assert echo_range_m(15001, 100, 50, 15.0) is None
    assert echo_range_m(15000, 100, 50, 15.0) == 15.0
    assert echo_range_m(0, 100, 50, 15.0) is None


def test_the_mount_offset_along_the_beam_is_added() -> None:
    assert echo_range_m(5000, 90, 50, 15.0, offset_m=0.4) == 5.4


def test_silence_longer_than_fault_s_is_a_fault_and_an_answer_clears_it() -> None:
    health = SonarHealth(fault_s=0.3, collapse_s=3.0, started_s=0.0)
    health.answered(1.0, 80)
    assert health.fault(1.29) is None
    assert health.fault(1.32) == "sonar: no answer for 0.3 s"
    health.answered(2.0, 80)
    assert health.fault(2.1) is None


def test_confidence_zero_for_collapse_s_is_a_fault() -> None:
    health = SonarHealth(fault_s=0.3, collapse_s=1.0)
    for i in range(12):
        health.answered(0.1 * i, 0)
    assert health.fault(1.1) == "sonar: confidence collapsed (0 % for 1.1 s)"
    health.answered(1.2, 10)
    assert health.fault(1.2) is None


def test_backoff_doubles_and_is_capped() -> None:
    assert [backoff_s(n) for n in (1, 2, 3, 4, 5, 9)] == [0.5, 1.0, 2.0, 4.0, 5.0, 5.0]


def status(t_s: float, mode: str = "GUIDED", armed: bool = True) -> AutopilotStatus:
    return AutopilotStatus(t_s, mode, armed)


def test_guided_and_armed_flies_and_a_sonar_fault_holds() -> None:
    guard = Guard(3.0, resume_on_guided=False, started_s=0.0)
    assert guard.assess(1.0, status(1.0), None).action == FLY
    verdict = guard.assess(1.1, status(1.0), "sonar: no answer for 0.4 s")
    assert (verdict.action, verdict.reason) == (HOLD, "sonar: no answer for 0.4 s")


def test_heartbeat_older_than_the_timeout_holds() -> None:
    guard = Guard(3.0, resume_on_guided=True, started_s=0.0)
    assert guard.assess(3.9, status(1.0), None).action == FLY
    verdict = guard.assess(4.1, status(1.0), None)
    assert (verdict.action, verdict.reason) == (HOLD, "autopilot: no HEARTBEAT for 3.1 s")


def test_disarmed_is_silent() -> None:
    guard = Guard(3.0, resume_on_guided=True, started_s=0.0)
    assert guard.assess(1.0, status(1.0, armed=False), None).action == SILENT


def test_manual_after_guided_latches_without_resume_on_guided() -> None:
    guard = Guard(3.0, resume_on_guided=False, started_s=0.0)
    assert guard.assess(1.0, status(1.0), None).action == FLY
    assert guard.assess(2.0, status(2.0, "MANUAL"), None).action == SILENT
    back = guard.assess(3.0, status(3.0), None)
    assert back.action == SILENT
    assert "resume_on_guided = false" in back.reason


def test_manual_after_guided_resumes_with_resume_on_guided() -> None:
    guard = Guard(3.0, resume_on_guided=True, started_s=0.0)
    assert guard.assess(1.0, status(1.0), None).action == FLY
    assert guard.assess(2.0, status(2.0, "MANUAL"), None).action == SILENT
    assert guard.assess(3.0, status(3.0), None).action == FLY


def test_not_guided_before_the_start_is_no_take_over() -> None:
    """GIVEN MANUAL before B1 ever flew (waiting for its mode switch) THEN GUIDED flies, even
    without resume_on_guided."""
    guard = Guard(3.0, resume_on_guided=False, started_s=0.0)
    assert guard.assess(0.5, status(0.5, "MANUAL"), None).action == SILENT
    assert guard.assess(1.0, status(1.0), None).action == FLY
