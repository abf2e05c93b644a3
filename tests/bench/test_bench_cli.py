"""bench.cli: one parser declares every user-facing option; the child entry points take only
their child role's options; a bad value is refused before anything runs."""

from __future__ import annotations

import json
from importlib.metadata import entry_points
from pathlib import Path

import pytest

from bench import b2kill, backend, cli, latency
from bench.fuzz import __main__ as fuzz_child
from bench.fuzz.runner import FuzzOptions
from bench.load import __main__ as load_child
from bench.load.runner import LoadOptions


def _auh_bench() -> object:
    (script,) = entry_points(group="console_scripts", name="auh-bench")
    return script.load()


def test_auh_bench_fuzz_help_lists_malicious_rounds(capsys: pytest.CaptureFixture[str]) -> None:
    """GIVEN the installed auh-bench console script
    WHEN ``auh-bench fuzz --help`` runs
    THEN it exits 0 and lists --malicious-rounds with every other fuzz option."""
    main = _auh_bench()
    assert main is cli.main
    with pytest.raises(SystemExit) as exited:
        cli.main(["fuzz", "--help"])
    assert exited.value.code == 0
    out = capsys.readouterr().out
    for option in ("--frames", "--seed", "--rate", "--quiet-seconds", "--burst-seconds"):
        assert option in out
    assert "--malicious-rounds" in out
    assert "--fuzz-rate" in out and "--json" in out


def test_the_one_parser_takes_malicious_rounds_for_fuzz() -> None:
    """GIVEN the auh-bench parser WHEN fuzz is given --malicious-rounds 7 THEN it is parsed."""
    args = cli._parser().parse_args(["fuzz", "--frames", "10", "--malicious-rounds", "7"])
    assert (args.command, args.frames, args.malicious_rounds) == ("fuzz", 10, 7)


def test_every_default_of_the_parser_is_the_benchmarks_own() -> None:
    """GIVEN each subcommand parsed with no options
    WHEN its defaults are compared with the benchmark's own option defaults
    THEN they agree, so the command and the module describe the same run."""
    parser = cli._parser()
    fuzz = parser.parse_args(["fuzz"])
    options = FuzzOptions()
    assert (fuzz.frames, fuzz.seed, fuzz.rate, fuzz.quiet_seconds) == (
        options.frames,
        options.seed,
        options.rate_hz,
        options.quiet_seconds,
    )
    assert (fuzz.malicious_rounds, fuzz.fuzz_rate, fuzz.burst_seconds) == (
        options.malicious_rounds,
        options.fuzz_rate_hz,
        options.burst_s,
    )
    load = parser.parse_args(["load"])
    assert (load.clients, load.rate, load.seconds) == (
        LoadOptions().clients,
        LoadOptions().rate_hz,
        LoadOptions().seconds,
    )
    lat = parser.parse_args(["latency"])
    defaults = latency.LatencyOptions()
    assert (lat.seconds, lat.rate, lat.pin, lat.closed_seconds, lat.warmup, lat.curve) == (
        defaults.seconds,
        defaults.rate_hz,
        defaults.pin,
        defaults.closed_seconds,
        defaults.warmup,
        defaults.curve,
    )
    kill = parser.parse_args(["b2kill"])
    assert (kill.trials, kill.seed, kill.json) == (b2kill.TRIALS, b2kill.SEED, None)
    cycles = parser.parse_args(["backend"])
    assert (cycles.scenario, cycles.cycles) == (None, backend.CYCLES)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fuzz", "--frames", "0"], "expected an integer >= 1, got 0"),
        (["fuzz", "--malicious-rounds", "0"], "expected an integer >= 1, got 0"),
        (["latency", "--seconds", "0"], "expected a number > 0, got 0"),
        (["b2kill", "--trials", "0"], "expected an integer >= 1, got 0"),
        (["backend", "--cycles", "-3"], "expected an integer >= 1, got -3"),
    ],
)
def test_a_bad_value_is_refused_by_name(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a count of 0 or a duration of 0 WHEN parsed THEN argparse exits 2 saying why."""
    with pytest.raises(SystemExit) as exited:
        cli.main(argv)
    assert exited.value.code == 2
    assert message in capsys.readouterr().err


def test_the_child_entry_points_do_not_take_the_users_options(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """GIVEN the fuzz and load child processes' own parsers
    WHEN given a user's option (--frames, --clients) instead of their child role
    THEN they refuse it: those options exist only in auh-bench."""
    with pytest.raises(SystemExit) as exited:
        fuzz_child.main(["--frames", "10"])
    assert exited.value.code == 2
    with pytest.raises(SystemExit) as exited:
        load_child.main(["--clients", "2"])
    assert exited.value.code == 2
    capsys.readouterr()


def test_b2kill_and_backend_are_subcommands_with_their_options() -> None:
    """GIVEN the parser WHEN b2kill and backend are given their options THEN all are parsed,
    and --scenario repeats."""
    parser = cli._parser()
    kill = parser.parse_args(["b2kill", "--trials", "3", "--seed", "5", "--json", "k.json"])
    assert (kill.command, kill.trials, kill.seed, kill.json) == ("b2kill", 3, 5, Path("k.json"))
    cycles = parser.parse_args(["backend", "--scenario", "open", "--scenario", "paper-p2p"])
    assert cycles.scenario == ["open", "paper-p2p"]


def test_auh_bench_backend_prints_its_table_and_writes_its_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN auh-bench backend on the open scenario for 50 cycles, with --json
    WHEN it runs
    THEN it exits 0, prints the scenario's row, and the JSON holds 50 timed cycles with
    ordered percentiles and a positive real-time factor."""
    out = tmp_path / "backend.json"
    assert cli.main(["backend", "--scenario", "open", "--cycles", "50", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "open" in printed and f"wrote {out}" in printed
    result = json.loads(out.read_text(encoding="utf-8"))
    figures = result["scenarios"]["open"]
    assert result["cycles"] == figures["n"] == 50
    assert figures["p50_us"] <= figures["p90_us"] <= figures["p99_us"] <= figures["max_us"]
    assert figures["sim_s_per_wall_s"] > 0.0
