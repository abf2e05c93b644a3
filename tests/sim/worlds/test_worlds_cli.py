"""sim.worlds.cli: ``auh-sil worlds FAMILY --seed N --out FILE.toml [--plot] [--set K=V]``."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from matplotlib.image import imread

from sim.plots import DPI, map_size_in
from sim.scenario import load_scenario
from sim.worlds import cli, generate


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="auh-sil")
    cli.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_writes_a_loadable_world_with_its_header(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a family, a seed and knobs WHEN the command runs THEN it writes a file that loads
    to the generated world, opens with a comment naming family, seed and knobs, leaves the
    vehicle and sonar tables out (their defaults), and draws nothing without --plot."""
    out = tmp_path / "sub" / "gaps.toml"
    args = parse(["worlds", "gaps", "--seed", "7", "--out", str(out), "--set", "count=3"])
    assert cli.run(args) == 0
    text = out.read_text()
    assert text.startswith("# gaps-7: a random world of the family 'gaps'")
    assert "seed 7" in text.splitlines()[0]
    assert "# knobs: count=3" in text
    assert "--set count=3" in text
    assert "[vehicle]" not in text and "[sonar]" not in text
    assert load_scenario(out) == generate("gaps", 7, count=3)
    assert not out.with_suffix(".png").exists()
    assert f"written to {out}" in capsys.readouterr().out


def test_plot_draws_the_world_beside_the_file(tmp_path: Path) -> None:
    """GIVEN --plot WHEN the command runs THEN FILE.png is a PNG of the map's size."""
    out = tmp_path / "shapes.toml"
    assert cli.run(parse(["worlds", "shapes", "--seed", "4", "--out", str(out), "--plot"])) == 0
    png = out.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    width_in, height_in = map_size_in(load_scenario(out).world.area)
    assert imread(png).shape[:2] == (round(height_in * DPI), round(width_in * DPI))


def test_list_knobs_and_bad_knobs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """GIVEN a list-valued knob, an unknown knob, a malformed --set WHEN run THEN the first
    works and the others exit 2 naming the knob, writing nothing."""
    out = tmp_path / "m.toml"
    argv = ["worlds", "mixed", "--seed", "2", "--out", str(out), "--set", 'families=["walls"]']
    assert cli.run(parse(argv)) == 0
    assert load_scenario(out).name == "mixed-2-walls"
    bad = tmp_path / "bad.toml"
    argv = ["worlds", "clutter", "--seed", "2", "--out", str(bad), "--set", "countt=3"]
    assert cli.run(parse(argv)) == 2
    assert "worlds clutter: countt: unknown key" in capsys.readouterr().err
    argv = ["worlds", "clutter", "--seed", "2", "--out", str(bad), "--set", "count"]
    assert cli.run(parse(argv)) == 2
    assert "--set count: expected KEY=VALUE" in capsys.readouterr().err
    assert not bad.exists()


def test_parse_knobs_reads_toml_values() -> None:
    """GIVEN KEY=VALUE strings WHEN parsed THEN numbers, booleans and arrays are TOML values
    and anything else a string."""
    assert cli.parse_knobs(["count=5", "width_m=1.5e2", "kind=L", "a=true", 'f=["x"]']) == {
        "count": 5,
        "width_m": 150.0,
        "kind": "L",
        "a": True,
        "f": ["x"],
    }
