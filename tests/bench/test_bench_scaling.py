"""bench.scaling: the scenarios it writes, its options, and its table and goal line (the
measurement itself is a benchmark, run by ``auh-bench scaling``, not here)."""

from __future__ import annotations

import argparse

import pytest

from bench import cli, scaling
from sim.scenario import loads_scenario


def test_the_scenario_written_is_an_open_area_of_that_size() -> None:
    """GIVEN 1000 x 1000 m WHEN its scenario is written and loaded THEN it is that rectangle,
    with no obstacles, the start at (4, 2) and north-south lanes."""
    scenario = loads_scenario(scaling.scenario_text(1000.0, 1000.0), "open.toml")
    assert scenario.name == "open-1000x1000"
    assert scenario.world.area == ((0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0), (0.0, 1000.0))
    assert scenario.world.obstacles == ()
    assert (scenario.start_x_m, scenario.start_y_m) == (4.0, 2.0)
    assert scenario.coverage.lane_heading_deg == 0.0


def test_sizes_are_parsed_and_bad_ones_refused_by_value() -> None:
    args = cli._parser().parse_args(["scaling", "--size", "400x300", "--size", "100X60"])
    assert args.size == [(400.0, 300.0), (100.0, 60.0)]
    assert cli._parser().parse_args(["scaling"]).size is None
    with pytest.raises(argparse.ArgumentTypeError, match="expected WIDTHxHEIGHT in metres"):
        scaling.parse_size("400")
    with pytest.raises(argparse.ArgumentTypeError, match=r"each side must be 20\.\.5000 m"):
        scaling.parse_size("10x300")


def row(width: float, height: float, report_s: float, report_mb: float) -> dict:
    return {
        "area_m": [width, height],
        "mission_time_s": 100.0,
        "b1_steps": 1000,
        "b1_wall_s": 2.0,
        "b1_cpu_s": 1.0,
        "b1_peak_rss_mb": 50.0,
        "b2_cpu_s": 0.5,
        "b2_peak_rss_mb": 140.0,
        "report_s": report_s,
        "report_peak_rss_mb": report_mb,
        "report_plots_s": report_s + 1.0,
        "report_plots_peak_rss_mb": report_mb + 10.0,
        "coverage_fraction": 0.99995,
    }


def test_the_table_has_a_row_per_area_and_judges_the_400_by_300_report() -> None:
    """GIVEN rows for 100 x 60 and 400 x 300 m WHEN reported THEN each area has its row and the
    goal line judges the 400 x 300 m report against 5 s and 200 MB; without that row, no
    goal line."""
    context = {"cpu_model": "cpu", "cpu_count": 2, "python": "3.11"}
    result = {"rows": [row(100, 60, 0.5, 60.0), row(400, 300, 2.5, 150.0)], "context": context}
    text = scaling.report(result)
    assert "100 x 60" in text and "400 x 300" in text
    assert "report of 400 x 300 m: 2.50 s, 150 MB peak" in text and ": met" in text
    result["rows"][1] = row(400, 300, 2.5, 250.0)
    assert scaling.goal(result) == (
        "report of 400 x 300 m: 2.50 s, 250 MB peak (goal <= 5 s, <= 200 MB): NOT met",
        False,
    )
    assert scaling.goal({"rows": [row(100, 60, 0.5, 60.0)], "context": context}) is None
