"""avoider_b2.main: the ``auh-b2`` command line, in-process (the real process is in
test_b2_process.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

import avoider_b2.main


def test_a_bad_config_is_refused_with_exit_2_naming_the_key(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """GIVEN a config with a misspelt key
    WHEN auh-b2 (``avoider_b2.main:main``, the console script's entry point) starts with it
    THEN it prints the ConfigError naming the key and returns 2."""
    config = tmp_path / "b2.toml"
    config.write_text("[grid]\ncell_size = 0.5\n")
    assert avoider_b2.main.main(["--config", str(config)]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip() == f"auh-b2 ERROR config: {config}: grid.cell_size: unknown key"
    assert captured.out == ""


def test_plaintext_off_loopback_is_refused_before_anything_is_bound(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """GIVEN --plaintext with a bind on every interface WHEN auh-b2 starts THEN it returns 2
    saying plaintext is for loopback only."""
    assert avoider_b2.main.main(["--bind", "tcp://0.0.0.0:5555", "--plaintext"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("auh-b2 ERROR config: command line: security.mode: plaintext is allowed")
    assert "'tcp://0.0.0.0:5555'" in err
