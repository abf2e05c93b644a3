"""``auh-deploy push/rollback --dry-run``: the exact commands, none of them run."""

from __future__ import annotations

from pathlib import Path

import pytest

from deploy import BOARDS
from deploy.cli import main


def dry_run(argv: list[str], capsys: pytest.CaptureFixture[str], path: Path) -> list[str]:
    """Run ``auh-deploy ARGV`` with PATH holding nothing (so any command actually started would
    fail); returns the printed lines."""
    path.mkdir(exist_ok=True)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PATH", str(path))
        code = main(argv)
    out, err = capsys.readouterr()
    assert (code, err) == (0, "")
    return out.splitlines()


@pytest.mark.parametrize("board", BOARDS)
def test_push_dry_run_prints_every_command(
    board: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a board and a non-root ssh user
    WHEN push --dry-run runs
    THEN it prints, in order: the stage, the rsync of the staged tree, the recipe run, and
    systemctl daemon-reload, enable and restart of that board's unit, each under sudo; and it
    stages nothing and starts nothing."""
    root = tmp_path / "stage"
    host = f"auh@{board}.vehicle.lan"
    lines = dry_run(
        ["push", "--board", board, "--host", host, "--root", str(root), "--dry-run"],
        capsys,
        tmp_path / "empty-path",
    )
    remote = f"/var/tmp/auh-deploy-{board}"
    assert lines == [
        f"auh-deploy stage --board {board} --root {root}",
        f"rsync -rlpt --checksum --delete {root}/ {host}:{remote}/",
        f"ssh {host} 'sudo sh {remote}/opt/auh/bin/auh-install install {remote}'",
        f"ssh {host} 'sudo systemctl daemon-reload'",
        f"ssh {host} 'sudo systemctl enable auh-{board}.service'",
        f"ssh {host} 'sudo systemctl restart auh-{board}.service'",
    ]
    assert not root.exists()


def test_push_as_root_needs_no_sudo(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """GIVEN root@ as the ssh user WHEN push --dry-run runs THEN no remote command uses sudo."""
    root = tmp_path / "stage"
    argv = ["push", "--board", "b1", "--host", "root@192.0.2.1", "--root", str(root)]
    lines = dry_run([*argv, "--dry-run"], capsys, tmp_path / "empty-path")
    assert lines[2:] == [
        "ssh root@192.0.2.1 'sh /var/tmp/auh-deploy-b1/opt/auh/bin/auh-install install "
        "/var/tmp/auh-deploy-b1'",
        "ssh root@192.0.2.1 'systemctl daemon-reload'",
        "ssh root@192.0.2.1 'systemctl enable auh-b1.service'",
        "ssh root@192.0.2.1 'systemctl restart auh-b1.service'",
    ]


def test_push_config_is_passed_to_the_stage(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN --config WHEN push --dry-run runs THEN the printed stage ships that config."""
    root, config = tmp_path / "stage", tmp_path / "site.toml"
    argv = ["push", "--board", "b2", "--host", "auh@b2", "--root", str(root)]
    lines = dry_run([*argv, "--config", str(config), "--dry-run"], capsys, tmp_path / "p")
    assert lines[0] == f"auh-deploy stage --board b2 --root {root} --config {config}"


@pytest.mark.parametrize("board", BOARDS)
def test_rollback_dry_run_prints_every_command(
    board: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a board WHEN rollback --dry-run runs THEN it prints the recipe's rollback from its
    installed place, daemon-reload, and a restart of the board's unit."""
    lines = dry_run(
        ["rollback", "--board", board, "--host", "auh@board", "--dry-run"],
        capsys,
        tmp_path / "empty-path",
    )
    assert lines == [
        "ssh auh@board 'sudo sh /opt/auh/bin/auh-install rollback'",
        "ssh auh@board 'sudo systemctl daemon-reload'",
        f"ssh auh@board 'sudo systemctl restart auh-{board}.service'",
    ]


@pytest.mark.parametrize("host", ["@b1", "auh@", "-oProxyCommand=x"])
def test_a_malformed_host_is_refused(host: str, capsys: pytest.CaptureFixture[str]) -> None:
    """GIVEN a host that is not USER@ADDRESS (or would be read by ssh as an option)
    WHEN push --dry-run runs
    THEN it exits 1 naming the host and prints no command."""
    code = main(["push", "--board", "b1", f"--host={host}", "--dry-run"])
    out, err = capsys.readouterr()
    assert code == 1
    assert out == ""
    assert err == f"auh-deploy: --host {host!r}: expected USER@ADDRESS\n"


def fake_ssh(path: Path, exit_code: int) -> Path:
    """An ``ssh`` in ``path`` that appends its arguments to ``path/calls`` and exits
    ``exit_code``; returns the calls file."""
    path.mkdir(exist_ok=True)
    calls = path / "calls"
    script = path / "ssh"
    script.write_text(f'#!/bin/sh\necho "$*" >> "{calls}"\nexit {exit_code}\n')
    script.chmod(0o755)
    return calls


def test_rollback_runs_each_command_in_order(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN an ssh that succeeds WHEN rollback runs for real THEN it runs the three remote
    commands in the order it prints them, and exits 0."""
    calls = fake_ssh(tmp_path / "bin", 0)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PATH", str(tmp_path / "bin"))
        code = main(["rollback", "--board", "b2", "--host", "auh@b2"])
    out, err = capsys.readouterr()
    assert (code, err) == (0, "")
    assert calls.read_text().splitlines() == [
        "auh@b2 sudo sh /opt/auh/bin/auh-install rollback",
        "auh@b2 sudo systemctl daemon-reload",
        "auh@b2 sudo systemctl restart auh-b2.service",
    ]
    assert len(out.splitlines()) == 3


def test_a_failing_command_stops_the_rest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN an ssh that exits 255 (the board is unreachable)
    WHEN rollback runs for real
    THEN it stops after the first command and exits 1 naming the command and its exit code."""
    calls = fake_ssh(tmp_path / "bin", 255)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PATH", str(tmp_path / "bin"))
        code = main(["rollback", "--board", "b1", "--host", "auh@b1"])
    out, err = capsys.readouterr()
    assert code == 1
    assert out == "ssh auh@b1 'sudo sh /opt/auh/bin/auh-install rollback'\n"
    assert err == "auh-deploy: failed with exit code 255: ssh\n"
    assert calls.read_text().splitlines() == ["auh@b1 sudo sh /opt/auh/bin/auh-install rollback"]
