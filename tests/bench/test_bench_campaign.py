"""bench.campaign: the figures from a campaign's summary, the table, the command line, and one
short real campaign."""

from __future__ import annotations

import pytest

from bench import campaign
from bench.cli import _parser


def _summary() -> dict:
    return {
        "missions": 10,
        "failed": 1,
        "throughput": {
            "cores": 2,
            "wall_s": 18.0,
            "missions_per_core_hour": 1000.0,
            "mean_split_s": {
                "b2_start_s": 0.5,
                "b1_start_s": 0.25,
                "flying_s": 1.0,
                "report_s": 0.25,
                "total_s": 2.0,
            },
        },
    }


def test_figures_carry_the_throughput_and_each_parts_share() -> None:
    """GIVEN a summary whose mean mission is 0.5 + 0.25 + 1.0 + 0.25 = 2 s WHEN turned into
    figures THEN the shares are 25 %, 12.5 %, 50 % and 12.5 %, and the counts pass through."""
    found = campaign.figures(_summary())
    assert found["missions"] == 10 and found["failed"] == 1 and found["jobs"] == 2
    assert found["missions_per_core_hour"] == 1000.0
    assert found["share"] == {
        "b2_start_s": 0.25,
        "b1_start_s": 0.125,
        "flying_s": 0.5,
        "report_s": 0.125,
    }


def test_report_has_a_row_per_workload_and_says_what_was_skipped() -> None:
    """GIVEN paper-case2 figures and a skipped mixed workload THEN one table row and a line
    saying why mixed was skipped."""
    result = {
        "jobs": 2,
        "profile": "ideal",
        "workloads": {
            "paper-case2": campaign.figures(_summary()),
            "mixed": {"skipped": "no worlds"},
        },
    }
    lines = campaign.report(result).splitlines()
    assert lines[4].split() == [
        "paper-case2",
        "10",
        "1",
        "1000.00",
        "0.50",
        "0.25",
        "1.00",
        "0.25",
        "2.00",
    ]
    assert lines[-1] == "mixed: skipped (no worlds)"


def test_the_subcommand_takes_its_options() -> None:
    args = _parser().parse_args(["campaign", "--missions", "5", "--worlds", "0", "--jobs", "1"])
    assert (args.command, args.missions, args.worlds, args.jobs) == ("campaign", 5, 0, 1)
    assert args.profile == "ideal"


@pytest.mark.slow
def test_a_short_campaign_is_measured() -> None:
    """GIVEN 2 paper-p2p missions on one job WHEN measured THEN both flew, the throughput is
    positive and every part of the split was measured."""
    result = campaign.run(missions=2, worlds=0, jobs=1, scenario="paper-p2p")
    found = result["workloads"]["paper-p2p"]
    assert found["missions"] == 2 and found["failed"] == 0 and found["jobs"] == 1
    assert found["missions_per_core_hour"] > 0
    assert all(found["split_s"][key] > 0 for key in campaign.SPLIT)
    assert result["workloads"]["mixed"] == {"skipped": "--worlds 0"}
