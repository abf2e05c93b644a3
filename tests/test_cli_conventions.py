"""The conventions every console script keeps: ``--version`` from the package metadata, the exit
codes the README's table gives (the code's EXIT_* constants), ``--check`` on both boards'
commands (validate, then exit without binding, connecting or moving), ``auh-sil check``, and
plain-text help."""

from __future__ import annotations

import ast
import importlib
import socket
import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]

EXIT_CODES = {
    "controller_b1.check": {"EXIT_OK": 0, "EXIT_FAILED": 1, "EXIT_USAGE": 2},
    "avoider_b2.main": {"EXIT_OK": 0, "EXIT_FAILED": 1, "EXIT_USAGE": 2},
    "sim.supervisor": {"EXIT_OK": 0, "EXIT_FAILED": 1, "EXIT_USAGE": 2, "EXIT_TIMEOUT": 3},
    "sim.worlds.cli": {"EXIT_OK": 0, "EXIT_USAGE": 2},
    "gis.area": {"EXIT_OK": 0, "EXIT_FAILED": 1, "EXIT_USAGE": 2},
    "bench.cli": {"EXIT_OK": 0, "EXIT_FAILED": 1},
    "deploy.cli": {"EXIT_OK": 0, "EXIT_FAILED": 1},
}
"""The README's table of exit codes, per module that defines them."""


def _entry(script: str):
    module, _, function = SCRIPTS[script].partition(":")
    return getattr(importlib.import_module(module), function)


def test_every_console_script_is_covered() -> None:
    assert set(SCRIPTS) == {"auh-b1", "auh-b2", "auh-sil", "auh-bench", "auh-deploy", "auh-mission"}


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_version_comes_from_the_package_metadata(script: str, capsys) -> None:
    """GIVEN a console script WHEN it is given --version THEN it prints its name and the
    installed distribution's version and exits 0."""
    with pytest.raises(SystemExit) as stopped:
        _entry(script)(["--version"])
    assert stopped.value.code == 0
    assert capsys.readouterr().out == f"{script} {metadata.version('auh-ccpp')}\n"


@pytest.mark.parametrize("module", sorted(EXIT_CODES))
def test_exit_code_constants_match_the_table(module: str) -> None:
    loaded = importlib.import_module(module)
    found = {name: getattr(loaded, name) for name in dir(loaded) if name.startswith("EXIT_")}
    assert found == EXIT_CODES[module]


@pytest.mark.parametrize(
    ("path", "table"),
    [("controller_b1/main.py", "controller_b1.check"), ("avoider_b2/main.py", "avoider_b2.main")],
)
def test_the_boards_mains_return_only_documented_codes(path: str, table: str) -> None:
    """GIVEN a board's main module WHEN every ``return <int>`` and ``return EXIT_*`` in it is read
    THEN each is one of the codes of its table (a new code needs a row in the README)."""
    tree = ast.parse((ROOT / path).read_text())
    codes = EXIT_CODES[table]
    returned = set()
    for node in ast.walk(tree):
        value = node.value if isinstance(node, ast.Return) else None
        if isinstance(value, ast.Constant) and type(value.value) is int:
            returned.add(value.value)
        elif isinstance(value, ast.Name) and value.id.startswith("EXIT_"):
            returned.add(codes[value.id])
    assert returned and returned <= set(codes.values())


def test_b1_help_is_plain_text(capsys) -> None:
    with pytest.raises(SystemExit):
        _entry("auh-b1")(["--help"])
    text = capsys.readouterr().out
    assert "``" not in text and text.startswith("usage: auh-b1")
    assert "auh-b1: the B1 controller process." in text


def test_b2_help_names_the_protocol_version_it_speaks(capsys) -> None:
    """GIVEN auh-b2 --help THEN it names the version B1 sends and the ones B2 decodes, from the
    protocol's constants (it said v1 after the protocol had moved on to v3)."""
    from protocol.messages import PROTOCOL_VERSION, SUPPORTED_VERSIONS

    with pytest.raises(SystemExit):
        _entry("auh-b2")(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    decoded = ", ".join(f"v{v}" for v in SUPPORTED_VERSIONS)
    assert f"(protocol v{PROTOCOL_VERSION}; decodes {decoded})" in text


def test_b1_check_validates_without_connecting(tmp_path: Path, capsys) -> None:
    """GIVEN B1 with the sim backend, plaintext to a loopback B2 that does not exist
    WHEN it is run with --check (and a telemetry directory)
    THEN it exits 0 at once, naming the scenario it checked, and makes no telemetry; a config
    with an unknown key and a scenario that does not exist each exit 2 naming it."""
    main = _entry("auh-b1")
    out = tmp_path / "telemetry"
    assert main(["--check", "--plaintext", "--telemetry", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert stdout.startswith("auh-b1 check (defaults): OK\n")
    assert "  scenario paper-case2: 'paper-case2', 2 obstacle(s), profile ideal\n" in stdout
    assert not out.exists()
    bad = tmp_path / "b1.toml"
    bad.write_text("colour = 'red'\n")
    assert main(["--check", "--config", str(bad)]) == 2
    assert main(["--check", "--plaintext", "--scenario", str(tmp_path / "none.toml")]) == 2
    assert f"auh-b1 ERROR check (defaults): {tmp_path / 'none.toml'}: no such file" in (
        capsys.readouterr().err
    )


def test_b1_check_reads_the_configured_mission_file(tmp_path: Path, capsys) -> None:
    """GIVEN a config that names a mission file (the field the hardware backend's config adds)
    WHEN it is checked THEN a good mission file passes and a broken one exits 2 naming its key."""
    from controller_b1.check import run_check
    from controller_b1.config import B1Config, SecurityConfig

    @dataclass(frozen=True)
    class WithMission(B1Config):
        mission_file: str = ""

    mission = tmp_path / "m.toml"
    mission.write_text("swath_m = 5.0\narea = [[0, 0], [50, 0], [50, 40]]\n")
    plaintext = SecurityConfig(mode="plaintext")
    assert run_check(WithMission(mission_file=str(mission), security=plaintext), None, None) == 0
    assert "  mission file " in capsys.readouterr().out
    mission.write_text("swath_m = 5.0\narea = [[0, 0], [50, 0]]\n")
    assert run_check(WithMission(mission_file=str(mission), security=plaintext), None, None) == 2
    assert capsys.readouterr().err == (
        f"auh-b1 ERROR check (defaults): {mission}: area: needs at least 3 points, got 2\n"
    )


def test_b2_check_validates_without_binding(tmp_path: Path, capsys) -> None:
    """GIVEN a port this test holds bound
    WHEN auh-b2 --check is told to bind it
    THEN it still exits 0 (it never binds); missing key files exit 2."""
    main = _entry("auh-b2")
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        assert main(["--check", "--plaintext", "--bind", f"tcp://127.0.0.1:{port}"]) == 0
    assert capsys.readouterr().out == (
        f"auh-b2 check (defaults): OK\n  bind tcp://127.0.0.1:{port}, security plaintext\n"
    )
    config = tmp_path / "b2.toml"
    config.write_text(f'[security]\nsecret_key = "{tmp_path / "none.key_secret"}"\n')
    assert main(["--check", "--config", str(config)]) == 2
    assert "no such key file" in capsys.readouterr().err


def test_sil_check_prints_the_plan(tmp_path: Path, capsys) -> None:
    """GIVEN paper-case2 WHEN auh-sil check THEN it prints the area, the obstacles, the 8 lanes
    and the 442.0 m that B1 plans for it (its mission.json's planned_length_m); a broken file
    exits 2 naming the key."""
    main = _entry("auh-sil")
    assert main(["check", "paper-case2"]) == 0
    assert capsys.readouterr().out == (
        "paper-case2: OK: scenario 'paper-case2'\n"
        "  area: 3072.0 m^2, 4 points, 64.0 x 48.0 m\n"
        "  obstacles: 2 (0 known no-go zone(s), 2 unknown)\n"
        "  plan: 8 lanes 8 m apart along 0.0 deg, 16 waypoints, planned length 442.0 m\n"
        "  start: (4, 2) heading 0 deg\n"
    )
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "x"\ncolour = "red"\n[area]\nwidth_m = 10.0\nheight_m = 10.0\n')
    assert main(["check", str(broken)]) == 2
    assert capsys.readouterr().err == f"auh-sil: error: {broken}: colour: unknown key\n"
