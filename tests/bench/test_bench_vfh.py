"""auh-bench vfh: the three inputs, and one short run of the whole benchmark.

Only structure, counts and the agreement of the two implementations are asserted, never a time.
"""

from __future__ import annotations

import json
from pathlib import Path

from bench import cli as bench
from bench import vfh


def test_the_inputs_are_a_few_echoes_a_full_sweep_and_b1s_narrow_fan() -> None:
    """GIVEN the benchmark inputs
    WHEN built
    THEN sparse is 5 pings 2 deg apart that all echo off the wall 8 m ahead; dense is bearings
    0..359 with 133 echoes; fan is B1's Table 1 sweep, 29 pings 1 deg apart over heading +-14
    deg, every one echoing off the wall at the 5 m danger range."""
    cases = vfh.cases()
    assert list(cases) == ["sparse", "dense", "fan"]
    sparse, dense, fan = cases["sparse"], cases["dense"], cases["fan"]
    assert sparse.bearings_deg == (356.0, 358.0, 0.0, 2.0, 4.0)
    assert all(8.0 <= r < 8.1 for r in sparse.ranges_m)
    assert dense.bearings_deg == tuple(float(b) for b in range(360))
    assert sum(r <= 15.0 for r in dense.ranges_m) == 133
    assert len(fan.bearings_deg) == 29
    assert sorted(fan.bearings_deg) == sorted(float(b % 360) for b in range(-14, 15))
    assert min(fan.ranges_m) == 5.0 and max(fan.ranges_m) < 5.2


def test_vfh_command_reports_every_case_with_agreeing_implementations(tmp_path: Path) -> None:
    """GIVEN auh-bench vfh with 100 timed numba calls per figure
    WHEN run with --json
    THEN each of the three cases has the promised figures with p50 <= p99 and a positive
    speedup, numba and the reference chose the same heading from the same primary histogram,
    every stage is timed, the service time and its parts are there, and the one-ping fusion
    is timed for the ray and for 10 and 25 deg beams with the cone's clearing on and off."""
    out = tmp_path / "vfh.json"
    assert bench.main(["vfh", "--repeats", "100", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert set(result["cases"]) == {"sparse", "dense", "fan"}
    for name, case in result["cases"].items():
        assert tuple(case)[: len(vfh.CASE_KEYS)] == vfh.CASE_KEYS, name
        assert 0.0 < case["numba_p50_us"] <= case["numba_p99_us"], name
        assert case["speedup"] > 0.0, name
        assert case["agree"] is True, name
        assert case["numba_heading_deg"] == case["reference_heading_deg"], name
        assert case["echoes"] == {"sparse": 5, "dense": 133, "fan": 29}[name]
        assert set(case["stages"]) == set(vfh.STAGES), name
    assert result["cases"]["dense"]["blocked_sectors"] > 0
    assert result["service_p50_us"] > 0.0
    assert set(result["service_parts_p50_us"]) == {"decode", "fuse", "decide", "encode"}
    assert result["repeats"] == {"numba": 100, "reference": 20}
    fusion = result["ping_fusion"]
    assert [(f["beam_width_deg"], f["cone_clearing"]) for f in fusion] == [
        (0.0, True),
        (10.0, False),
        (10.0, True),
        (25.0, False),
        (25.0, True),
    ]
    assert all(0.0 < f["p50_us"] <= f["p99_us"] for f in fusion)
