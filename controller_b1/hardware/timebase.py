"""B1's clock on the hardware backend: the autopilot's boot clock, run on between its messages by
the wall clock. Pure: times come in as arguments.

The pose is stamped on the autopilot's clock (``time_boot_ms`` of ``LOCAL_POSITION_NED`` and
``ATTITUDE``), so B1 keeps that clock for everything it times on the vehicle (mission time,
pings, the sounder's and the autopilot's silences). On a real autopilot it runs at wall-clock
rate; a simulated one may run faster (``python -m sim.plant --speedup N``), and B1 then runs at
its pace. Between two messages the clock runs on at wall-clock rate, so a silent autopilot does
not stop B1's time (its silence must still be noticed). The clock never goes back: a message
older than what was already extrapolated holds it until the autopilot catches up, and an
autopilot that rebooted (its boot clock jumping back by more than ``REBOOT_S``) is taken up
from where B1's time stands.
"""

from __future__ import annotations

import threading

REBOOT_S = 1.0


class Timebase:
    def __init__(self, wall_s: float) -> None:
        self._lock = threading.Lock()
        self._anchor_t = 0.0
        self._anchor_wall = wall_s
        self._boot_ref: float | None = None
        self._t_at_boot_ref = 0.0
        self._last_boot = 0.0
        self._shown = 0.0

    def observe(self, boot_s: float, wall_s: float) -> None:
        """A message from the autopilot stamped ``boot_s`` arrived at ``wall_s``."""
        with self._lock:
            if self._boot_ref is None or boot_s < self._last_boot - REBOOT_S:
                self._boot_ref = boot_s
                self._t_at_boot_ref = self._now(wall_s)
            self._last_boot = boot_s
            self._anchor_t = self._t_at_boot_ref + (boot_s - self._boot_ref)
            self._anchor_wall = wall_s

    def now(self, wall_s: float) -> float:
        """B1's time at ``wall_s``, seconds since the backend started."""
        with self._lock:
            return self._now(wall_s)

    def _now(self, wall_s: float) -> float:
        self._shown = max(self._shown, self._anchor_t + (wall_s - self._anchor_wall))
        return self._shown
