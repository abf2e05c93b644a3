"""The campaign's progress: missions done and failed, the running collision count, the median
coverage and an ETA; a bar redrawn in place on a terminal, a plain line now and then elsewhere.
The clock is an argument, so the line can be tested."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping
from typing import Any, TextIO

from sim.campaign.stats import OK, median

PLAIN_PERIOD_S = 10.0
"""Between plain lines (a log file should show progress, not one line per mission)."""


def eta_text(seconds: float | None) -> str:
    """``1h02m``, ``3m20s``, ``12s``; ``?`` when unknown."""
    if seconds is None:
        return "?"
    seconds = max(0, round(seconds))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours}h{minutes:02d}m"
    if minutes:
        return f"{minutes}m{secs:02d}s"
    return f"{secs}s"


class CampaignProgress:
    """Counts rows as they come; ``previous`` rows (a resumed campaign's) count as done but not
    towards the ETA, which is this invocation's pace times what is left."""

    def __init__(
        self,
        stream: TextIO,
        total: int,
        previous: Iterable[Mapping[str, Any]] = (),
        *,
        tty: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
        width: int = 24,
    ) -> None:
        self._stream = stream
        self._tty = stream.isatty() if tty is None else tty
        self._clock = clock
        self._started = clock()
        self._last_plain = self._started
        self._width = width
        self.total = total
        self.done = 0
        self.failed = 0
        self.collisions = 0
        self.coverage: list[float] = []
        self._flown_now = 0
        for row in previous:
            self._count(row)

    def _count(self, row: Mapping[str, Any]) -> None:
        self.done += 1
        if row["exit_status"] != OK:
            self.failed += 1
            return
        self.collisions += int(row["collisions"])
        self.coverage.append(float(row["coverage"]))

    def update(self, row: Mapping[str, Any]) -> None:
        self._count(row)
        self._flown_now += 1
        now = self._clock()
        if self._tty:
            self._stream.write("\r\x1b[2K" + self.line(now))
            self._stream.flush()
        elif now - self._last_plain >= PLAIN_PERIOD_S or self.done == self.total:
            self._last_plain = now
            print(f"auh-sil campaign {self.line(now)}", file=self._stream, flush=True)

    def line(self, now: float) -> str:
        """``[#####---] 37/200 (2 failed) collisions 5, median coverage 97.1%, ETA 3m20s``."""
        fraction = self.done / self.total if self.total else 1.0
        filled = round(fraction * self._width)
        bar = "#" * filled + "-" * (self._width - filled)
        middle = median(self.coverage)
        coverage = "-" if middle is None else f"{middle:.1%}"
        eta = None
        if self._flown_now:
            eta = (now - self._started) / self._flown_now * (self.total - self.done)
        return (
            f"[{bar}] {self.done}/{self.total} ({self.failed} failed) "
            f"collisions {self.collisions}, median coverage {coverage}, ETA {eta_text(eta)}"
        )

    def finish(self) -> None:
        if self._tty:
            self._stream.write("\n")
            self._stream.flush()
