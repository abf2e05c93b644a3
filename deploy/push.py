"""``auh-deploy push`` and ``rollback``: the commands that install a staged release on a board, or
make its previous release current again, over ssh and rsync.

``push`` stages, copies the tree to the board with rsync over ssh, runs the recipe there, then
``systemctl daemon-reload``, ``enable`` and ``restart``. ``rollback`` makes the previous release
current again. With ``dry_run`` both print every command and run none.
"""

from __future__ import annotations

import shlex
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

from deploy import DeployError
from deploy.stage import find_source_tree, stage

REMOTE_STAGE = "/var/tmp/auh-deploy-{board}"
"""Where push copies the staged tree on the board (kept between pushes, so rsync sends only what
changed)."""

REMOTE_RECIPE = "/opt/auh/bin/auh-install"
"""Where the recipe installs itself on the board (rollback runs it from there)."""


def _remote(host: str, argv: Sequence[str]) -> list[str]:
    """``ssh HOST 'COMMAND'``, with sudo unless the remote user is root."""
    user = host.split("@", 1)[0] if "@" in host else ""
    command = list(argv) if user == "root" else ["sudo", *argv]
    return ["ssh", host, shlex.join(command)]


def push_commands(board: str, host: str, root: Path) -> list[list[str]]:
    """Every command ``push`` runs after staging into ``root``, in order."""
    remote_stage = REMOTE_STAGE.format(board=board)
    unit = f"auh-{board}.service"
    recipe = f"{remote_stage}/opt/auh/bin/auh-install"
    return [
        ["rsync", "-rlpt", "--checksum", "--delete", f"{root}/", f"{host}:{remote_stage}/"],
        _remote(host, ["sh", recipe, "install", remote_stage]),
        _remote(host, ["systemctl", "daemon-reload"]),
        _remote(host, ["systemctl", "enable", unit]),
        _remote(host, ["systemctl", "restart", unit]),
    ]


def rollback_commands(board: str, host: str) -> list[list[str]]:
    """Every command ``rollback`` runs: the previous release goes live and the unit restarts."""
    unit = f"auh-{board}.service"
    return [
        _remote(host, ["sh", REMOTE_RECIPE, "rollback"]),
        _remote(host, ["systemctl", "daemon-reload"]),
        _remote(host, ["systemctl", "restart", unit]),
    ]


def _stage_command(board: str, root: Path, config: Path | None) -> list[str]:
    command = ["auh-deploy", "stage", "--board", board, "--root", str(root)]
    return [*command, "--config", str(config)] if config else command


def _run(commands: Sequence[Sequence[str]], dry_run: bool) -> None:
    for command in commands:
        print(shlex.join(command), flush=True)
        if not dry_run:
            result = subprocess.run(list(command), check=False)
            if result.returncode != 0:
                raise DeployError(f"failed with exit code {result.returncode}: {command[0]}")


def check_host(host: str) -> str:
    """``host`` if it is USER@ADDRESS (or ADDRESS) and cannot be read by ssh as an option."""
    user, _, address = host.rpartition("@")
    if not address or ("@" in host and not user) or host.startswith("-"):
        raise DeployError(f"--host {host!r}: expected USER@ADDRESS")
    return host


def push(
    board: str,
    host: str,
    source: Path | None = None,
    root: Path | None = None,
    config: Path | None = None,
    dry_run: bool = False,
) -> None:
    """Stage ``board`` from ``source`` (default: this project's tree) into ``root`` (default:
    SOURCE/build/auh-deploy/BOARD), then install it on ``host`` and restart its unit."""
    host = check_host(host)
    source = source or find_source_tree()
    staged = root or source / "build" / "auh-deploy" / board
    print(shlex.join(_stage_command(board, staged, config)), flush=True)
    if not dry_run:
        # The default root is this tool's own scratch space, so a stale one is replaced; a root
        # the caller names must be new or empty, and stage refuses anything else.
        if root is None and staged.exists():
            shutil.rmtree(staged)
        stage(board, staged, source, config)
    _run(push_commands(board, host, staged), dry_run)


def rollback(board: str, host: str, dry_run: bool = False) -> None:
    """Make the previous release on ``host`` current again and restart ``board``'s unit."""
    _run(rollback_commands(board, check_host(host)), dry_run)
