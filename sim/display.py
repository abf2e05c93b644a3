"""What ``auh-sil`` shows while a mission flies: B1's progress lines parsed, and a bar redrawn in
place on a terminal (plain lines elsewhere), with the orchestrator's messages in between."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TextIO

_PROGRESS = re.compile(r"\bprogress waypoint=(\d+)/(\d+) mode=(\S+) t_s=(-?\d+(?:\.\d*)?)")


@dataclass(frozen=True)
class Progress:
    """One ``auh-b1 INFO progress waypoint=3/17 mode=cruise t_s=123.4`` line."""

    waypoint: int
    total: int
    mode: str
    t_s: float


def parse_progress(line: str) -> Progress | None:
    """B1's progress line -> Progress (waypoint index out of the total, mode, sim seconds)."""
    match = _PROGRESS.search(line)
    if match is None:
        return None
    waypoint, total, mode, t_s = match.groups()
    return Progress(int(waypoint), int(total), mode, float(t_s))


def progress_bar(progress: Progress, width: int = 30) -> str:
    """A one-line bar of waypoints done out of the total, with the mode and the sim time."""
    fraction = min(1.0, progress.waypoint / progress.total) if progress.total > 0 else 0.0
    filled = round(fraction * width)
    bar = "#" * filled + "-" * (width - filled)
    return (
        f"[{bar}] waypoint {progress.waypoint}/{progress.total} "
        f"{progress.mode:<7} t={progress.t_s:.1f} s"
    )


class Display:
    """Where the run's progress shows: a bar redrawn in place on a terminal, plain lines (one per
    waypoint) otherwise. Messages clear the bar first so the two never overwrite each other."""

    def __init__(self, stream: TextIO, tty: bool | None = None) -> None:
        self._stream = stream
        self._tty = stream.isatty() if tty is None else tty
        self._bar_shown = False
        self._last_waypoint: tuple[int, int] | None = None

    def message(self, text: str) -> None:
        self._clear()
        print(f"auh-sil {text}", file=self._stream, flush=True)

    def progress(self, progress: Progress) -> None:
        if self._tty:
            self._stream.write("\r\x1b[2K" + progress_bar(progress))
            self._stream.flush()
            self._bar_shown = True
            return
        key = (progress.waypoint, progress.total)
        if key != self._last_waypoint:
            self._last_waypoint = key
            self.message(
                f"progress waypoint={progress.waypoint}/{progress.total} "
                f"mode={progress.mode} t_s={progress.t_s:.1f}"
            )

    def finish(self) -> None:
        self._clear()

    def _clear(self) -> None:
        if self._bar_shown:
            self._stream.write("\n")
            self._stream.flush()
            self._bar_shown = False
