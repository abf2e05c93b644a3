"""What a Ping1D reading means, and whether the sounder can be trusted: pure, times as arguments.

A reading is ``distance_mm`` with ``confidence_pct``. It is an echo at ``distance_mm / 1000`` m
when the confidence reaches the threshold and the distance lies inside (0, max range]; anything
else is "no echo": the device always reports its strongest return, and a weak one is the noise
floor, not an obstacle. The sounder is *faulty* (B1 holds the vehicle: it would fly blind) when no
reading has come for ``fault_s``, or when every reading for ``collapse_s`` had confidence 0 (a
transducer out of the water, or fouled, reports nothing at all even where the noise floor would
give a little).
"""

from __future__ import annotations

from dataclasses import dataclass


def echo_range_m(
    distance_mm: int,
    confidence_pct: int,
    threshold_pct: int,
    max_range_m: float,
    offset_m: float = 0.0,
) -> float | None:
    """The range of a reading in metres from the vehicle's centre, or None for no echo.

    ``offset_m``: how far the transducer sits ahead of the centre along its beam (the mount
    offsets projected on the beam), added to the measured distance."""
    if confidence_pct < threshold_pct or distance_mm <= 0:
        return None
    range_m = distance_mm / 1000.0 + offset_m
    if not 0.0 < range_m <= max_range_m:
        return None
    return range_m


@dataclass
class SonarHealth:
    """The sounder's health from the readings' times (the backend's clock, seconds).

    ``answered(t_s, confidence)`` for each reading, ``silent(t_s)`` for a request that got none;
    :meth:`fault` says what is wrong at ``t_s``, or None."""

    fault_s: float
    collapse_s: float
    started_s: float = 0.0
    last_answer_s: float | None = None
    zero_since_s: float | None = None

    def answered(self, t_s: float, confidence_pct: int) -> None:
        self.last_answer_s = t_s
        if confidence_pct > 0:
            self.zero_since_s = None
        elif self.zero_since_s is None:
            self.zero_since_s = t_s

    def fault(self, t_s: float) -> str | None:
        since = self.started_s if self.last_answer_s is None else self.last_answer_s
        if t_s - since > self.fault_s:
            return f"sonar: no answer for {t_s - since:.1f} s"
        if (
            self.collapse_s > 0.0
            and self.zero_since_s is not None
            and t_s - self.zero_since_s >= self.collapse_s
        ):
            return f"sonar: confidence collapsed (0 % for {t_s - self.zero_since_s:.1f} s)"
        return None


def backoff_s(failures: int, first_s: float = 0.5, cap_s: float = 5.0) -> float:
    """Delay before reconnect attempt ``failures`` (1, 2, ...): doubling from ``first_s``, capped
    (a pulled cable is retried twice a second at first, then every 5 s, never flooding the log)."""
    return min(cap_s, first_s * 2.0 ** max(0, failures - 1))
