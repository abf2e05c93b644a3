"""bench.revisit: the benchmark's survey has the holes and echoes it says, its plan and escape
find what they should, and the command prints every figure (the timings are not asserted)."""

from __future__ import annotations

import pytest

from bench import cli, revisit


def test_the_survey_has_holes_rocks_and_walls() -> None:
    """GIVEN the seeded survey THEN it has hundreds of echo points and many uncovered regions,
    and building it twice gives the same map."""
    cmap, echoes = revisit.survey()
    again, _ = revisit.survey()
    assert echoes > 1000
    assert cmap.covered == again.covered and cmap.echo_hits == again.echo_hits
    assert len(cmap.uncovered_regions(10.0, 2)) >= 15
    assert 0.9 < cmap.covered_fraction() < 0.99


def test_one_run_plans_covers_escapes_and_reports(capsys: pytest.CaptureFixture[str]) -> None:
    """GIVEN one run WHEN auh-bench revisit runs THEN regions are planned, the U-trap escape is
    trapped, the map sizes are the documented ones, and the table names every figure."""
    assert cli.main(["revisit", "--runs", "1", "--stamps", "50"]) == 0
    out = capsys.readouterr().out
    for label in ("plan median s", "regions planned", "escape: trapped", "mark_swept", "1000x1000"):
        assert label in out
    result = revisit.run(runs=1, stamp_calls=10)
    assert result["plan"]["planned_regions"] >= 10
    assert result["escape"]["trapped"] is True
    assert result["map"]["300x200"]["bytes"] == 2 * 620 * 420
    assert result["map"]["1000x1000"]["bytes"] <= 2_000_000


def test_the_parser_defaults_are_the_benchmarks_own() -> None:
    """GIVEN auh-bench revisit with no options THEN its runs and stamps are the module's."""
    args = cli._parser().parse_args(["revisit"])
    assert (args.runs, args.stamps) == (revisit.RUNS, revisit.STAMP_CALLS)
