"""A fixed subset of the random-world campaigns, flown by ``auh-sil campaign`` with the real
processes: one world of each family nobody tuned for on the ideal profile, and three of them on
the realistic one.

The full campaigns are benchmarks, reported in the README; this subset keeps CI honest about the
same outcomes within the suite's time budget. Each mission must have no contact, keep a clearance,
stay inside the fence and cover its reachable free area.

The navigation goals are a clearance of at least 0.5 m and coverage of at least 0.99 of the
reachable area, and this subset meets both: its worst clearance is 1.40 m (the edges world;
1.15 m, the shapes world, a release before) and its lowest coverage 0.999 (the clutter world; the
waypoints world, at 0.995 before its lane ends came to stop short of obstacles, now covers
1.000). The thresholds below are the goals
themselves. They used to sit below what the subset flew (0.25 m and 0.95, when the walls world
passed 0.31 m from an obstacle and the waypoints world covered 0.955): a world's clearance moves by
tenths of a metre with any change to the paths, and these 8 missions are checked, not tuned on.
What lifted coverage was a target within reach (B2 flies to a target whose straight line is r_rs
clear, where VFH+ alone refused revisit points near obstacles), and the fence as a limit on
directions rather than a band of obstacle cells. The second world of each family is left out for
the suite's time.

The realistic profile (a 10 deg cone, noise, dropouts, spurious echoes, a current and a drifting
navigation estimate) flies three of the same worlds, chosen by what they cost to fly, not by how
they fly: a realistic mission costs three to four times an ideal one, and clutter, edges and
waypoints take 1,838, 3,387 and 3,665 s of mission time against 4,980-8,800 s for walls, shapes
and traps (corners and gaps are the two largest worlds). Their thresholds are the realistic goals
themselves, per mission: 0.3 m, the truth within the fence margin plus 1 m, and 0.98 of the
reachable area (the goal is the fifth percentile of a campaign; it is not met over 30 `mixed`
worlds, see the README). These three meet them: 1.38 m at the least (waypoints), 2.19 m
beyond the area at the most (edges), 0.981 covered at the least (waypoints, 0.0008 over the
threshold).
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

FAMILIES = {
    "ideal": ("clutter", "corners", "walls", "traps", "gaps", "edges", "waypoints", "shapes"),
    "realistic": ("clutter", "edges", "waypoints"),
}
"""Which families each profile flies, the first world of each (seed 1): 11 missions, for the
15-minute suite."""
SEEDS = (1,)
FENCE_MARGIN_M = 2.0
NAV_ERROR_M = 1.0
"""What the realistic goal allows the truth beyond the fence for the navigation estimate's error."""
THRESHOLDS = {
    # profile: (minimum clearance m, fence excursion beyond the area m, minimum coverage)
    "ideal": (0.5, FENCE_MARGIN_M, 0.99),
    "realistic": (0.3, FENCE_MARGIN_M + NAV_ERROR_M, 0.98),
}


def _world(tmp_path: Path, family: str, seed: int) -> Path:
    path = tmp_path / f"{family}-{seed}.toml"
    subprocess.run(
        [sys.executable, "-m", "sim", "worlds", family, "--seed", str(seed), "--out", str(path)],
        check=True,
        capture_output=True,
        timeout=120,
    )
    return path


def _campaign(tmp_path: Path, profile: str, family: str) -> list[dict[str, str]]:
    """One family's worlds flown one after another (``--jobs 1``): the suite runs the families
    side by side instead, one per core."""
    worlds = [_world(tmp_path, family, seed) for seed in SEEDS]
    out = tmp_path / "campaign"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "sim",
            "campaign",
            "--scenarios",
            ",".join(map(str, worlds)),
            "--profile",
            profile,
            "--out",
            str(out),
            "--jobs",
            "1",
            "--no-plots",
        ],
        capture_output=True,
        text=True,
        timeout=540,
    )
    with (out / "campaign.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(worlds), done.stderr[-2000:]
    return rows


def _coverage(row: dict[str, str]) -> float:
    """Coverage of the reachable free area where the campaign reports it, else of the free
    area (which only makes the check stricter)."""
    value = row.get("coverage_reachable") or row["coverage"]
    return float(value)


@pytest.mark.parametrize(
    ("profile", "family"),
    [
        pytest.param(profile, family, marks=pytest.mark.xdist_group(f"{profile}-{family}"))
        for profile, families in FAMILIES.items()
        for family in families
    ],
)
def test_unseen_worlds_are_covered_without_contact_inside_the_fence(
    tmp_path: Path, profile: str, family: str
) -> None:
    clearance_m, fence_m, coverage = THRESHOLDS[profile]
    rows = _campaign(tmp_path, profile, family)
    problems = []
    for row in rows:
        name = row["mission"]
        if row["exit_status"] != "ok":
            problems.append(f"{name}: {row['exit_status']} {row['failure']}")
            continue
        if int(row["collisions"]) != 0:
            problems.append(f"{name}: {row['collisions']} contact(s)")
        if row["min_clearance_m"] and float(row["min_clearance_m"]) < clearance_m:
            problems.append(f"{name}: clearance {float(row['min_clearance_m']):.2f} m")
        if float(row["fence_excursion_m"] or 0.0) > fence_m:
            problems.append(f"{name}: {float(row['fence_excursion_m']):.2f} m beyond the area")
        if _coverage(row) < coverage:
            problems.append(f"{name}: coverage {_coverage(row):.4f}")
    assert problems == []
