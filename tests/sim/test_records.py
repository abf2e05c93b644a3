"""sim.records: the telemetry readers check the writer's headers and every value, naming the file
and line of anything wrong."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from controller_b1.telemetry import Telemetry
from sim import records


def test_what_b1_writes_is_what_the_readers_accept(tmp_path: Path) -> None:
    """GIVEN one step and one decision written by B1's telemetry writer WHEN read back THEN the
    headers match (one definition of each) and the values come back."""
    telemetry = Telemetry(tmp_path)
    telemetry.step(0.1, 1.0, 2.0, 359.0, "cruise", None)
    telemetry.decision(4, 0.1, (1.0, 2.0, 359.0), (1.0, 12.0), 10.5, "avoiding", 812.5)
    telemetry.close()
    trajectory = records.read_trajectory(tmp_path / "trajectory.csv")
    decisions = records.read_decisions(tmp_path / "decisions.csv")
    assert trajectory.xy_m.tolist() == [[1.0, 2.0]] and trajectory.mode == ("cruise",)
    assert math.isnan(trajectory.desired_heading_deg[0])
    assert decisions.seq.tolist() == [4] and decisions.answer_heading_deg.tolist() == [10.5]
    assert decisions.rtt_us.tolist() == [812.5]


def test_a_trajectory_with_another_header_is_refused_naming_the_file(tmp_path: Path) -> None:
    """GIVEN a trajectory.csv whose header lacks desired_heading_deg WHEN read THEN the error
    names the file, line 1 and the expected header."""
    path = tmp_path / "trajectory.csv"
    path.write_text("t_s,x_m,y_m,heading_deg,mode\n0.1,0,0,0,cruise\n")
    expected = (
        f"{path}: line 1: expected the header t_s,x_m,y_m,heading_deg,mode,desired_heading_deg, "
        "got ['t_s', 'x_m', 'y_m', 'heading_deg', 'mode']"
    )
    with pytest.raises(records.ReportError) as caught:
        records.read_trajectory(path)
    assert str(caught.value) == expected


def test_a_bad_trajectory_value_is_refused_naming_line_and_column(tmp_path: Path) -> None:
    """GIVEN a non-number in row 2 WHEN read THEN the error names line 3 and the column; an
    empty desired heading reads as NaN."""
    path = tmp_path / "trajectory.csv"
    path.write_text(
        "t_s,x_m,y_m,heading_deg,mode,desired_heading_deg\n"
        "0.10,1.000,2.000,0.00,hold,\n"
        "0.20,1.000,oops,0.00,cruise,12.50\n"
    )
    with pytest.raises(
        records.ReportError, match=r"trajectory.csv: line 3: y_m: not a number: 'oops'$"
    ):
        records.read_trajectory(path)
    path.write_text(
        "t_s,x_m,y_m,heading_deg,mode,desired_heading_deg\n"
        "0.10,1.000,2.000,0.00,hold,\n"
        "0.20,1.000,2.500,359.00,cruise,12.50\n"
    )
    trajectory = records.read_trajectory(path)
    assert trajectory.mode == ("hold", "cruise")
    assert math.isnan(trajectory.desired_heading_deg[0])
    assert trajectory.desired_heading_deg[1] == 12.5
    assert trajectory.xy_m.tolist() == [[1.0, 2.0], [1.0, 2.5]]


def test_decisions_without_an_answer_read_as_nan(tmp_path: Path) -> None:
    """GIVEN an answered, a blocked and a timed-out DECIDE WHEN read THEN answers and RTTs are
    NaN exactly where none came."""
    path = tmp_path / "decisions.csv"
    path.write_text(
        "seq,t_s,x_m,y_m,heading_deg,target_x_m,target_y_m,answer_heading_deg,mode,rtt_us\n"
        "3,1.00,0.000,0.000,0.00,0.000,10.000,267.50,avoiding,812.5\n"
        "5,1.20,0.000,0.000,0.00,0.000,10.000,,blocked,640.0\n"
        "7,1.40,0.000,0.000,0.00,0.000,10.000,,timeout,\n"
    )
    decisions = records.read_decisions(path)
    assert decisions.seq.tolist() == [3, 5, 7]
    assert decisions.mode == ("avoiding", "blocked", "timeout")
    assert decisions.answer_heading_deg[0] == 267.5
    assert np.isnan(decisions.answer_heading_deg[1:]).all()
    assert decisions.rtt_us[:2].tolist() == [812.5, 640.0] and math.isnan(decisions.rtt_us[2])


def test_histogram_records_need_one_value_per_sector(tmp_path: Path) -> None:
    """GIVEN no histograms file THEN no records; GIVEN a record whose masked histogram is short
    THEN the error names the line and the key."""
    path = tmp_path / "histograms.jsonl"
    assert records.read_histograms(path) == []
    good = {"primary": [0.0] * 4, "binary": [0] * 4, "masked": [0] * 4, "params": {}}
    bad = dict(good, masked=[0] * 3)
    path.write_text(json.dumps(good) + "\n" + json.dumps(bad) + "\n")
    with pytest.raises(records.ReportError, match=r"line 2: masked: expected one value per sector"):
        records.read_histograms(path)


def test_the_fast_trajectory_reader_agrees_with_the_row_by_row_one(tmp_path: Path) -> None:
    """GIVEN B1's telemetry of 500 steps (modes changing, desired headings present and absent)
    WHEN read THEN numpy's reader gives exactly what the row-by-row checker gives; a desired
    heading of 'nan' or a row with a field too many goes to the checker, which names its line."""
    telemetry = Telemetry(tmp_path)
    for i in range(500):
        mode = ("cruise", "survey", "hold")[i % 3]
        telemetry.step(0.1 * i, 0.37 * i, 1.0 - 0.01 * i, (7.3 * i) % 360.0, mode, i * 0.5 or None)
    telemetry.close()
    path = tmp_path / "trajectory.csv"
    fast = records.read_trajectory(path)
    slow_rows = records._rows(path, records.TRAJECTORY_HEADER)
    assert len(fast) == len(slow_rows) == 500
    assert records._fast_trajectory(path) is not None
    for k, name in enumerate(records.TRAJECTORY_HEADER[:4]):
        assert getattr(fast, name).tolist() == [float(row[k]) for _, row in slow_rows]
    assert fast.mode == tuple(row[4] for _, row in slow_rows)
    expected = [float(row[5]) if row[5] else math.nan for _, row in slow_rows]
    assert np.array_equal(fast.desired_heading_deg, np.asarray(expected), equal_nan=True)
    lines = path.read_text().splitlines()
    path.write_text("\n".join([*lines[:3], lines[3].rsplit(",", 1)[0] + ",nan", *lines[4:]]))
    with pytest.raises(records.ReportError, match=r"line 4: desired_heading_deg: not finite"):
        records.read_trajectory(path)
    path.write_text("\n".join([*lines[:5], lines[5] + ",1", *lines[6:]]))
    with pytest.raises(records.ReportError, match=r"line 6: expected 6 fields, got 7"):
        records.read_trajectory(path)
