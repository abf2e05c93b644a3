"""What B1 records of a mission, as plain files in one directory (the shell's only file output
besides mission progress):

* ``trajectory.csv``: one row per control step,
  ``t_s,x_m,y_m,heading_deg,mode,desired_heading_deg`` (desired empty when there is none);
* ``decisions.csv``: one row per DECIDE,
  ``seq,t_s,x_m,y_m,heading_deg,target_x_m,target_y_m,answer_heading_deg,mode,rtt_us``
  (mode is B2's free/avoiding/blocked, ``timeout``, or ``refused`` when B2 answered ERROR);
* ``histograms.jsonl``: the VFH+ stage outputs of the first decisions of each avoidance;
* ``mission.json``: the plan and the outcome, written at the end.

Numbers are written with fixed precision so that the same mission gives the same bytes.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, TextIO

TRAJECTORY_HEADER = "t_s,x_m,y_m,heading_deg,mode,desired_heading_deg"
DECISIONS_HEADER = (
    "seq,t_s,x_m,y_m,heading_deg,target_x_m,target_y_m,answer_heading_deg,mode,rtt_us"
)


def _num(value: float | None, digits: int = 3) -> str:
    return "" if value is None else f"{value:.{digits}f}"


class Telemetry:
    """Writes the mission record into ``directory`` (nothing at all when it is None)."""

    def __init__(self, directory: str | Path | None) -> None:
        self.directory = Path(directory) if directory else None
        self._trajectory: TextIO | None = None
        self._decisions: TextIO | None = None
        self._histograms: TextIO | None = None
        if self.directory is not None:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._trajectory = self._open("trajectory.csv", TRAJECTORY_HEADER)
            self._decisions = self._open("decisions.csv", DECISIONS_HEADER)
            self._histograms = self._open("histograms.jsonl", None)

    def _open(self, name: str, header: str | None) -> TextIO:
        assert self.directory is not None
        handle = open(self.directory / name, "w", encoding="utf-8", newline="\n")  # noqa: SIM115
        if header:
            handle.write(header + "\n")
        return handle

    def step(
        self,
        t_s: float,
        x_m: float,
        y_m: float,
        heading_deg: float,
        mode: str,
        desired_deg: float | None,
    ) -> None:
        if self._trajectory is not None:
            self._trajectory.write(
                f"{t_s:.2f},{x_m:.3f},{y_m:.3f},{heading_deg:.2f},{mode},{_num(desired_deg, 2)}\n"
            )

    def decision(
        self,
        seq: int,
        t_s: float,
        pose: tuple[float, float, float],
        target: tuple[float, float],
        answer_deg: float | None,
        mode: str,
        rtt_us: float | None,
    ) -> None:
        if self._decisions is not None:
            self._decisions.write(
                f"{seq},{t_s:.2f},{pose[0]:.3f},{pose[1]:.3f},{pose[2]:.2f},"
                f"{target[0]:.3f},{target[1]:.3f},{_num(answer_deg, 2)},{mode},"
                f"{_num(rtt_us, 1)}\n"
            )

    def histograms(self, record: dict[str, Any]) -> None:
        if self._histograms is not None:
            self._histograms.write(json.dumps(record, separators=(",", ":")) + "\n")

    def finish(self, summary: dict[str, Any]) -> None:
        """Write ``mission.json`` atomically and close every file."""
        self.close()
        if self.directory is None:
            return
        path = self.directory / "mission.json"
        temporary = path.with_suffix(".json.tmp")
        with open(temporary, "w", encoding="utf-8") as handle:
            json.dump(summary, handle, indent=2, sort_keys=True)
            handle.write("\n")
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)

    def close(self) -> None:
        for handle in (self._trajectory, self._decisions, self._histograms):
            if handle is not None and not handle.closed:
                handle.close()
