"""sim.campaign.plan and the command line: the mission list, the seeds, the family path (with a
stand-in for sim.worlds), campaign.json on resume, and the fence excursion."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from protocol.tomlconf import ConfigError
from sim.campaign import cli, plan, results
from sim.campaign import mission as one
from sim.scenario import SCENARIO_DIR, load_scenario, loads_scenario
from sim.sil import RunOptions, run_mission


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["campaign", *argv])


def test_seeds_ranges_and_lists() -> None:
    """GIVEN seed texts WHEN parsed THEN ranges expand in order, repeats count once, and a bad
    piece is an error naming it."""
    assert plan.parse_seeds("1-5") == [1, 2, 3, 4, 5]
    assert plan.parse_seeds("7") == [7]
    assert plan.parse_seeds("3,1-2,2,9-10") == [3, 1, 2, 9, 10]
    with pytest.raises(ConfigError, match="'a' is not N or N-M"):
        plan.parse_seeds("1,a")
    with pytest.raises(ConfigError, match="'5-2' runs backwards"):
        plan.parse_seeds("5-2")
    with pytest.raises(ConfigError, match="'-1'"):
        plan.parse_seeds("-1")


def test_worlds_are_a_count_from_1_or_the_worlds_themselves() -> None:
    """GIVEN --worlds texts WHEN parsed THEN a bare N is worlds 1..N, a range or a list names
    the worlds (so worlds 201-300 fly without 1-200), and 0 or a bad piece is an error naming
    --worlds."""
    assert plan.parse_worlds("3") == [1, 2, 3]
    assert plan.parse_worlds("201-203") == [201, 202, 203]
    assert plan.parse_worlds("41,79,5-6") == [41, 79, 5, 6]
    with pytest.raises(ConfigError, match="--worlds: must be at least 1, got 0"):
        plan.parse_worlds("0")
    with pytest.raises(ConfigError, match="--worlds: world seeds start at 1, got 0"):
        plan.parse_worlds("0-2")
    with pytest.raises(ConfigError, match="--worlds: 'x' is not N or N-M"):
        plan.parse_worlds("1,x")


def test_scenarios_command_line_gives_world_major_missions(tmp_path: Path) -> None:
    """GIVEN --scenarios with two built-ins and a file, --seeds 1-3 WHEN planned THEN 9
    missions, world by world, a built-in by name and the file by its text and stem."""
    world = tmp_path / "my world.toml"
    world.write_text((SCENARIO_DIR / "open.toml").read_text())
    args = _args("--scenarios", f"paper-p2p, paper-case2,{world}", "--seeds", "1-3", "--out", "o")
    missions = cli.missions_of(args)
    assert [m.id for m in missions] == [
        "paper-p2p-s1",
        "paper-p2p-s2",
        "paper-p2p-s3",
        "paper-case2-s1",
        "paper-case2-s2",
        "paper-case2-s3",
        "my_world-s1",
        "my_world-s2",
        "my_world-s3",
    ]
    assert missions[0].builtin == "paper-p2p" and missions[0].scenario_text is None
    assert missions[-1].builtin is None and missions[-1].world == "my world"
    assert missions[-1].scenario_text == world.read_text()
    assert {m.profile for m in missions} == {"ideal"}


def test_bad_scenarios_are_clear_errors(tmp_path: Path) -> None:
    """GIVEN an unknown name, a missing file or a world twice THEN errors that say which."""
    with pytest.raises(ConfigError, match="nope: unknown scenario"):
        cli.missions_of(_args("--scenarios", "nope", "--out", "o"))
    with pytest.raises(ConfigError, match=r"missing\.toml: cannot read"):
        cli.missions_of(_args("--scenarios", str(tmp_path / "missing.toml"), "--out", "o"))
    with pytest.raises(ConfigError, match="two worlds named open"):
        cli.missions_of(_args("--scenarios", "open,open", "--out", "o"))


def test_family_missions_generate_their_world_into_the_mission_dir(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """GIVEN a stand-in sim.worlds (families ("clutter", "mixed"), generate = a renamed built-in)
    WHEN --family mixed --worlds 3 --seeds 1-2 is planned and one mission prepared THEN 6
    missions mixed-0001-s1 .. mixed-0003-s2, and world.toml in its directory reads back as the
    generated world, ready for ``auh-sil run``."""
    import dataclasses

    calls: list[tuple[str, int]] = []

    def generate(family: str, seed: int):
        calls.append((family, seed))
        return dataclasses.replace(load_scenario("paper-case1"), name=f"{family}-{seed}")

    monkeypatch.setattr(one, "families", lambda: ("clutter", "mixed"))
    monkeypatch.setattr(one, "generate_world", generate)
    missions = cli.missions_of(
        _args("--family", "mixed", "--worlds", "3", "--seeds", "1-2", "--out", "o")
    )
    assert [m.id for m in missions] == [f"mixed-{w:04d}-s{s}" for w in (1, 2, 3) for s in (1, 2)]
    later = cli.missions_of(_args("--family", "mixed", "--worlds", "201-202", "--out", "o"))
    assert [(m.id, m.world_seed) for m in later] == [("mixed-0201-s1", 201), ("mixed-0202-s1", 202)]
    assert {(m.family, m.world_seed) for m in missions[2:4]} == {("mixed", 2)}
    runner = plan.Runner(RunOptions, run_mission)
    options, family = one.prepare(missions[3], plan.Settings(runner=runner), tmp_path)
    assert family == "mixed"
    assert calls == [("mixed", 2)]
    assert options.scenario == str(tmp_path / "world.toml") and options.seed == 2
    assert not options.plots
    written = loads_scenario((tmp_path / "world.toml").read_text())
    assert written == dataclasses.replace(load_scenario("paper-case1"), name="mixed-2")
    with pytest.raises(ConfigError, match="unknown family 'walls'"):
        cli.missions_of(_args("--family", "walls", "--out", "o"))


def test_a_mixed_world_is_counted_under_the_family_it_drew() -> None:
    """GIVEN sim.worlds' names (``mixed-3-traps``) THEN the drawn family; a name without a
    known family, or a family that draws nothing, stays as it is."""
    known = ("clutter", "traps", "mixed")
    assert one.drawn_family("mixed", "mixed-3-traps", known) == "traps"
    assert one.drawn_family("mixed", "mixed-3-unknown", known) == "mixed"
    assert one.drawn_family("clutter", "clutter-12", known) == "clutter"
    assert one.drawn_family("mixed", "other-3-traps", known) == "mixed"


def test_family_without_sim_worlds_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """GIVEN a build without random worlds THEN --family says so."""
    monkeypatch.setattr(one, "families", lambda: ())
    with pytest.raises(ConfigError, match="no random worlds"):
        cli.missions_of(_args("--family", "mixed", "--out", "o"))


def test_resume_refuses_a_directory_of_another_command(tmp_path: Path) -> None:
    """GIVEN a campaign directory WHEN the same parameters start it THEN it is accepted; WHEN
    other seeds or another profile do THEN a ConfigError names what differs; a non-empty
    directory without campaign.json is refused too."""
    out = tmp_path / "c"
    first = cli.missions_of(_args("--scenarios", "paper-p2p", "--seeds", "1-2", "--out", "o"))
    settings = plan.Settings()
    results.start(out, plan.parameters(first, settings))
    results.start(out, plan.parameters(first, settings))
    assert json.loads((out / "campaign.json").read_text())["missions"][1]["id"] == "paper-p2p-s2"
    other = cli.missions_of(_args("--scenarios", "paper-p2p", "--seeds", "1-3", "--out", "o"))
    with pytest.raises(ConfigError, match=r"different campaign command \(differs in: missions\)"):
        results.start(out, plan.parameters(other, settings))
    with pytest.raises(ConfigError, match="differs in: profile, timeout_s"):
        results.start(
            out, plan.parameters(first, plan.Settings(profile="realistic", timeout_s=5.0))
        )
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "x").write_text("x")
    with pytest.raises(ConfigError, match=r"holds no campaign\.json"):
        results.start(stray, plan.parameters(first, settings))


def test_realistic_profile_reaches_run_options_or_is_refused(tmp_path: Path) -> None:
    """GIVEN the realistic profile WHEN RunOptions has a profile field THEN it carries it;
    WHEN it has none (a build before profiles) THEN the mission is refused, never flown ideal."""
    import dataclasses

    settings = plan.Settings(runner=plan.Runner(RunOptions, run_mission), profile="realistic")
    if "profile" in {f.name for f in dataclasses.fields(RunOptions)}:
        options = one.run_options("open", tmp_path, 3, settings, None, None)
        assert options.profile == "realistic"  # type: ignore[attr-defined]
    else:
        with pytest.raises(ConfigError, match="ideal profile only"):
            one.run_options("open", tmp_path, 3, settings, None, None)


def test_fence_excursion_is_the_largest_distance_outside(tmp_path: Path) -> None:
    """GIVEN a truth track inside a 10 x 10 area, then out by 0.5 m east and 1.5 m south THEN
    1.5 m; a track that stays inside gives 0; a file that is no truth track is refused."""
    import numpy as np

    area = ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))
    inside = np.array([1.0, 5.0, 9.9])
    assert one.fence_excursion_m(inside, inside, area) == 0.0
    header = "t_s,x_m,y_m,heading_deg,speed_mps,clearance_m\n"
    rows = ["0.0,5.0,5.0,0,0,9", "0.1,10.5,5.0,0,0,9", "0.2,4.0,-1.5,0,0,9", "0.3,5.0,5.0,0,0,9"]
    (tmp_path / "truth_track.csv").write_text(header + "\n".join(rows) + "\n")
    x, y = one.track_xy(tmp_path)
    assert list(x) == [5.0, 10.5, 4.0, 5.0] and list(y) == [5.0, 5.0, -1.5, 5.0]
    assert one.fence_excursion_m(x, y, area) == pytest.approx(1.5)
    (tmp_path / "truth_track.csv").write_text("t,x\n1,2\n")
    with pytest.raises(ValueError, match="not a truth track"):
        one.track_xy(tmp_path)
