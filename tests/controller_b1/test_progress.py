"""controller_b1.progress: atomic, mission-bound progress records."""

from __future__ import annotations

import random
import signal
import sys
import time
from pathlib import Path

import pytest

from controller_b1 import progress
from controller_b1.mission import Progress
from sim import processes
from sim.processes import LoggedProcess

WAYPOINTS = ((0.0, 10.0), (10.0, 10.0), (10.0, 20.0))
MISSION = progress.fingerprint("case", WAYPOINTS)


def _saved(index: int = 2) -> progress.Saved:
    return progress.Saved(
        Progress(index, tuple(range(index - 1)), (index - 1,), 12.5, (10.0, 10.0)),
        (9.5, 10.2, 91.0),
        300.25,
    )


def test_a_record_round_trips(tmp_path: Path) -> None:
    path = tmp_path / "progress.json"
    progress.write(path, _saved(), MISSION)
    assert progress.read(path, MISSION, len(WAYPOINTS)) == _saved()
    assert [p.name for p in tmp_path.iterdir()] == ["progress.json"]


def test_no_record_means_a_fresh_start(tmp_path: Path) -> None:
    assert progress.read(tmp_path / "progress.json", MISSION, 3) is None


def test_a_corrupt_record_is_refused_with_its_file_named(tmp_path: Path) -> None:
    path = tmp_path / "progress.json"
    path.write_bytes(b'{"format": "auh-b1-progress", "ver')
    with pytest.raises(progress.ProgressError, match=r"progress.json: corrupt progress record"):
        progress.read(path, MISSION, 3)


def test_another_missions_record_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "progress.json"
    progress.write(path, _saved(), progress.fingerprint("other", WAYPOINTS))
    with pytest.raises(progress.ProgressError) as caught:
        progress.read(path, MISSION, 3)
    assert "progress of another mission" in str(caught.value)
    assert "start over with --fresh" in str(caught.value)


def test_a_foreign_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "progress.json"
    path.write_text('{"hello": 1}')
    with pytest.raises(progress.ProgressError, match=r"not a B1 progress record$"):
        progress.read(path, MISSION, 3)


def test_inconsistent_indices_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "progress.json"
    bad = progress.Saved(Progress(2, (0,), (), 0.0, (0.0, 0.0)), (0.0, 0.0, 0.0), 0.0)
    progress.write(path, bad, MISSION)
    with pytest.raises(progress.ProgressError, match=r"do not add up to index 2$"):
        progress.read(path, MISSION, 3)


WRITER = """
import sys
from pathlib import Path
from controller_b1 import progress
from controller_b1.mission import Progress
path = Path(sys.argv[1])
i = 0
while True:
    i += 1
    saved = progress.Saved(Progress(1, (0,), (), float(i), (0.0, 0.0)), (i, i, 0.0), float(i))
    progress.write(path, saved, sys.argv[2])
    if i == 1:
        print("first", flush=True)
"""


def test_a_kill_during_writing_never_leaves_a_torn_record(tmp_path: Path) -> None:
    """GIVEN a process rewriting its record as fast as it can WHEN it is SIGKILLed at 20 random
    moments THEN every time the record on disk parses and belongs to the mission."""
    rng = random.Random(20261212)
    path = tmp_path / "progress.json"
    for trial in range(20):
        child = LoggedProcess(
            [sys.executable, "-c", WRITER, str(path), MISSION], tmp_path / "writer.log"
        )
        try:
            child.wait_for("^first$", 30.0)
            time.sleep(rng.uniform(0.0, 0.05))
        finally:
            processes.send(child.proc, signal.SIGKILL)
            child.proc.wait(10.0)
        saved = progress.read(path, MISSION, 3)
        assert saved is not None, f"trial {trial}: no record"
        assert saved.progress.index == 1
