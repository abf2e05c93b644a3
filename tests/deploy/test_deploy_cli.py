"""``auh-deploy`` (deploy.cli): the installed command, its subcommands and their options."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

AUH_DEPLOY = Path(sys.prefix) / "bin/auh-deploy"

OPTIONS = {
    "stage": ["--board", "--source", "--root", "--config", "--wheel"],
    "push": ["--board", "--source", "--host", "--root", "--config", "--dry-run"],
    "rollback": ["--board", "--host", "--dry-run"],
    "keys": ["--out", "--board"],
}
"""Each subcommand's options, in the order --help lists them."""


def help_text(*args: str) -> str:
    result = subprocess.run(
        [str(AUH_DEPLOY), *args, "--help"], capture_output=True, text=True, timeout=60, check=False
    )
    assert (result.returncode, result.stderr) == (0, ""), result.stderr
    return result.stdout


def test_help_lists_the_four_subcommands() -> None:
    """GIVEN the installed auh-deploy WHEN run with --help THEN it exits 0 and lists stage, push,
    rollback and keys, in that order, each with its one-line help."""
    text = help_text()
    listed = re.findall(r"^    (\w+)\s+\S", text, re.M)
    assert listed == ["stage", "push", "rollback", "keys"]
    assert text.startswith("usage: auh-deploy [-h] [--version] COMMAND ...\n")
    assert "``" not in text


@pytest.mark.parametrize("command", OPTIONS)
def test_each_subcommand_keeps_its_options(command: str) -> None:
    """GIVEN a subcommand WHEN its --help is printed THEN it names exactly its options."""
    text = help_text(command)
    assert re.findall(r"^  (--[a-z-]+)", text, re.M) == OPTIONS[command]


def test_a_missing_subcommand_is_a_usage_error() -> None:
    """GIVEN no subcommand WHEN auh-deploy runs THEN it exits 2 with argparse's usage error."""
    result = subprocess.run([str(AUH_DEPLOY)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr.endswith("error: the following arguments are required: COMMAND\n")
