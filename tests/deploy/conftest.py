"""Fixtures of the deploy checks (the helpers live in deploy_helpers.py)."""

from __future__ import annotations

import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from deploy_helpers import HOST_UNIT_DIRS, NotifyListener, install_into, stage_board, staged_wheel

from deploy import BOARDS


@pytest.fixture(scope="session")
def staged(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Both boards staged once with the shipped example configs: board -> staged root."""
    roots: dict[str, Path] = {}
    for board in BOARDS:
        root = tmp_path_factory.mktemp(f"staged-{board}")
        # One build serves both boards: the wheel is the same, only what goes with it differs.
        stage_board(board, root, wheel=staged_wheel(roots["b1"]) if roots else None)
        roots[board] = root
    return roots


@pytest.fixture(scope="session")
def installed(
    staged: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> Callable[[str], Path]:
    """``installed(board)``: the staged tree installed by the real recipe into a scratch root
    (once per session), with the host's systemd unit directory copied in so systemd-analyze can
    resolve the default dependencies under ``--root``."""
    units = next((d for d in HOST_UNIT_DIRS if (d / "sysinit.target").exists()), None)
    roots: dict[str, Path] = {}

    def install(board: str) -> Path:
        if board not in roots:
            root = tmp_path_factory.mktemp(f"installed-{board}")
            install_into(staged[board], root)
            if units is not None:
                shutil.copytree(units, root / "usr/lib/systemd/system", symlinks=True)
            roots[board] = root
        return roots[board]

    return install


@pytest.fixture
def notify_listener(tmp_path: Path) -> Iterator[NotifyListener]:
    listener = NotifyListener(str(tmp_path / "notify.sock"))
    try:
        yield listener
    finally:
        listener.close()
