"""Single pings as B1's loop takes them: which driver readings may be used, when the sounder is
due, what goes on the wire for a reading, and where an echo lies. Pure: times are arguments."""

from __future__ import annotations

import math

from controller_b1.drivers import Ping
from protocol import no_echo_m


def valid_range(ping: Ping, max_range_m: float) -> bool:
    """A driver reading B1 may forward: no echo, or a finite range in [0, max]."""
    r = ping.range_m
    if r is None:
        return True
    if isinstance(r, bool) or not isinstance(r, (int, float)):
        return False
    return math.isfinite(r) and 0.0 <= r <= max_range_m


def wire_range(ping: Ping, max_range_m: float) -> float:
    """The range RANGES carries for a valid reading: "no echo" travels as its own value."""
    return no_echo_m(max_range_m) if ping.range_m is None else ping.range_m


def echo_point(x_m: float, y_m: float, ping: Ping) -> tuple[float, float] | None:
    """The obstacle point (world metres) an echo names, pinged from (x_m, y_m); None for no
    echo."""
    if ping.range_m is None:
        return None
    bearing = math.radians(ping.bearing_deg)
    return (x_m + ping.range_m * math.sin(bearing), y_m + ping.range_m * math.cos(bearing))


class PingSchedule:
    """The sounder's rate: one ping per ``ping_period_s`` of backend time at most."""

    def __init__(self) -> None:
        self.next_s = -math.inf

    def take(self, t_s: float, period_s: float) -> bool:
        """Whether a ping is due at ``t_s``; if so, the next one is due ``period_s`` later."""
        if t_s + 1e-9 < self.next_s:
            return False
        self.next_s = t_s + period_s
        return True
