"""sim.sil: the child commands, the scenario listing and the command line of auh-sil (the
supervisor and the display have their own tests)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sim import sil
from sim.scenario import SCENARIO_DIR, builtin_names


def test_commands_follow_the_process_contract(tmp_path: Path) -> None:
    """GIVEN run options WHEN the child commands are built THEN they carry the contract's flags,
    and a scenario file is passed as an absolute path while a name passes as is."""
    options = sil.RunOptions(
        scenario="paper-p2p", out_dir=tmp_path, seed=7, realtime=True, log_level="debug"
    )
    endpoint = "tcp://127.0.0.1:40000"
    assert sil.b2_command(endpoint)[1:] == ["-m", "avoider_b2", "--bind", endpoint, "--plaintext"]
    assert sil.b1_command(options, endpoint)[1:] == [
        "-m",
        "controller_b1",
        "--backend",
        "sim",
        "--scenario",
        "paper-p2p",
        "--connect",
        endpoint,
        "--plaintext",
        "--telemetry",
        str(tmp_path),
        "--log-level",
        "debug",
        "--seed",
        "7",
        "--realtime",
    ]
    scenario_file = tmp_path / "mine.toml"
    scenario_file.write_text("name = 'mine'\n")
    assert sil.scenario_argument(str(scenario_file)) == str(scenario_file.resolve())
    assert sil.scenario_argument("open") == "open"


def test_list_scenarios_gives_names_and_first_comment_lines(tmp_path: Path) -> None:
    """GIVEN scenario files with a leading comment (or none) WHEN listed THEN each name comes
    with its first comment line, sorted by name; the built-ins include the four of the paper."""
    (tmp_path / "b.toml").write_text('# b: Second one.\n# more\nname = "b"\n')
    (tmp_path / "a.toml").write_text('name = "a"\n')
    (tmp_path / "c.toml").write_text('\n# Third: no prefix to drop.\nname = "c"\n')
    assert sil.list_scenarios(tmp_path) == [
        ("a", ""),
        ("b", "Second one."),
        ("c", "Third: no prefix to drop."),
    ]


def test_auh_sil_scenarios_prints_every_built_in_with_its_description(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """GIVEN the built-in scenario files WHEN ``auh-sil scenarios`` THEN exit 0 and one line per
    built-in, names aligned, each with the first comment line of its file."""
    assert sil.main(["scenarios"]) == sil.EXIT_OK
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == builtin_names()
    assert {"open", "paper-p2p", "paper-case1", "paper-case2"} <= set(builtin_names())
    by_name = {line.split()[0]: line for line in lines}
    first = (SCENARIO_DIR / "paper-p2p.toml").read_text().splitlines()[0]
    assert by_name["paper-p2p"].endswith(first.removeprefix("# paper-p2p:").strip())
    assert len({line.index(line.split()[1]) for line in lines}) == 1


def test_main_refuses_a_broken_scenario_before_starting_anything(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a scenario file with an unknown key WHEN ``auh-sil run`` THEN exit 2 with the
    loader's message naming the file and the key, and no telemetry directory is made."""
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "x"\ncolour = "red"\n[area]\nwidth_m = 10.0\nheight_m = 10.0\n')
    out_dir = tmp_path / "out"
    code = sil.main(["run", str(broken), "--out", str(out_dir)])
    assert code == sil.EXIT_USAGE
    assert f"{broken}: colour: unknown key" in capsys.readouterr().err
    assert not out_dir.exists()


def test_matplotlib_stays_out_of_the_orchestrator_report_and_backend() -> None:
    """GIVEN a fresh interpreter WHEN the orchestrator, the report and the sim backend are
    imported THEN matplotlib is not (it is loaded only to draw, after the run)."""
    code = (
        "import sys, sim.sil, sim.report, sim.backend; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
