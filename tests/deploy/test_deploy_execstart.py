"""The staged units' ExecStart= lines, run for real under a notify socket this test binds, the way
systemd runs them: READY=1 arrives, WATCHDOG=1 keeps coming, SIGSTOP stops it, SIGCONT brings it
back, SIGTERM ends the process cleanly and nothing is left behind.

Only what the board's systemd and filesystem provide is stood in for: the venv prefix becomes this
test's venv, /etc/auh the staged etc directory, and the directories systemd would create
(StateDirectory=, LogsDirectory=, CacheDirectory=) scratch directories, and the unit's
LoadCredential= copy of the secret key a credentials directory of fresh keys. The configs are the
shipped examples (CURVE) with the link addresses moved to loopback, since this host is neither
board, and the public key paths moved to the fresh keys.
"""

from __future__ import annotations

import os
import re
import signal
import sys
from pathlib import Path

import pytest
from deploy_helpers import (
    UNIT_PREFIX,
    NotifyListener,
    Service,
    UnitFile,
    exec_start,
    local_config,
    service_env,
    session_members,
    stage_board,
    staged_wheel,
    wait_for_message,
)

from deploy import keys
from protocol.transport import free_tcp_port
from sim.supervisor import ANY_LOOPBACK_PORT

pytestmark = pytest.mark.slow

WATCHDOG_USEC = 1_000_000
"""The watchdog this test asks for: 1 s, so pings come every 0.5 s."""
READY_TIMEOUT_S = 180.0
"""As long as the B2 unit's TimeoutStartSec= (a cold numba JIT)."""
PING_TIMEOUT_S = 30.0
"""Generous: a ping is due every 0.5 s, but this machine's two cores are shared."""
SILENT_S = 3.0
"""How long a stopped process is listened to: six watchdog intervals."""


def staged_service(
    board: str,
    tmp_path: Path,
    staged: dict[str, Path],
    listener: NotifyListener,
    **config_values: str | bool,
) -> Service:
    """Stage ``board`` with its example config (``config_values`` replaced, public keys from a
    fresh ``auh-deploy keys`` run) and start the unit's ExecStart= with the unit's Environment=,
    NOTIFY_SOCKET, WATCHDOG_USEC and the secret key where LoadCredential= puts it."""
    key_dir = tmp_path / "keys"
    keys.generate(key_dir, ("b1", "b2"))
    if board == "b1":
        config_values = {"server_key": str(key_dir / "b1/b2.key"), **config_values}
    else:
        config_values = {"authorized_dir": str(key_dir / "b2/authorized"), **config_values}
    config = local_config(board, tmp_path / f"{board}.toml", **config_values)
    root = tmp_path / "stage"
    stage_board(board, root, config=config, wheel=staged_wheel(staged[board]))
    unit = UnitFile.parse((root / f"etc/systemd/system/auh-{board}.service").read_text())
    argv = exec_start_on_host(unit, root)
    env = unit.environment()
    if "NUMBA_CACHE_DIR" in env:
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "cache-auh-b2")
    env.update(NOTIFY_SOCKET=listener.address, WATCHDOG_USEC=str(WATCHDOG_USEC))
    credential = unit.one("Service.LoadCredential").split(":", 1)[0]
    assert (key_dir / board / credential).is_file(), credential
    env["CREDENTIALS_DIRECTORY"] = str(key_dir / board)
    return Service(argv, service_env(env), tmp_path / f"{board}.log")


def exec_start_on_host(unit: UnitFile, root: Path) -> list[str]:
    """ExecStart= with the venv prefix and /etc/auh rewritten to this host's places."""
    argv = exec_start(unit, {UNIT_PREFIX: sys.prefix, "/etc/auh": str(root / "etc/auh")})
    assert Path(argv[0]).is_file(), f"{argv[0]}: not installed in this test's venv"
    return argv


def check_supervision(service: Service, listener: NotifyListener) -> None:
    """The whole systemd-side story of one service: ready, pinging, silent while stopped,
    pinging again, then a clean stop that leaves no process."""
    try:
        wait_for_message(listener, "READY=1", service, READY_TIMEOUT_S)
        for _ in range(3):
            wait_for_message(listener, "WATCHDOG=1", service, PING_TIMEOUT_S)

        os.kill(service.proc.pid, signal.SIGSTOP)
        service.wait_stopped()
        listener.drain()  # sent before the stop took hold
        silent = listener.recv(SILENT_S)
        assert silent is None, f"a stopped process sent {silent!r}"

        os.kill(service.proc.pid, signal.SIGCONT)
        wait_for_message(listener, "WATCHDOG=1", service, PING_TIMEOUT_S)

        code = service.terminate()
        # systemd counts both a 0 exit and death by SIGTERM as a clean stop.
        assert code in (0, -signal.SIGTERM), f"exit {code}:\n{service.log()}"
        assert session_members(service.proc.pid) == []
    finally:
        service.stop()


def test_b2_execstart_is_supervised(
    staged: dict[str, Path], tmp_path: Path, notify_listener: NotifyListener
) -> None:
    """GIVEN the staged B2 unit's ExecStart= with its Environment= (an empty numba cache: a cold
    start) and a loopback bind
    WHEN run under a notify socket with WATCHDOG_USEC=1 s
    THEN READY=1 arrives after the warm-up, WATCHDOG=1 keeps coming, SIGSTOP silences it, SIGCONT
    resumes it, and SIGTERM ends it cleanly with nothing left behind."""
    service = staged_service("b2", tmp_path, staged, notify_listener, bind=ANY_LOOPBACK_PORT)
    check_supervision(service, notify_listener)
    assert any((tmp_path / "cache-auh-b2").rglob("*.nbi")), "numba wrote no cache to its dir"
    assert re.search(r"READY bind=tcp://127\.0\.0\.1:[1-9]\d* security=curve key=", service.log())


def test_b1_execstart_is_supervised_while_b2_is_absent(
    staged: dict[str, Path], tmp_path: Path, notify_listener: NotifyListener
) -> None:
    """GIVEN the staged B1 unit's ExecStart= with the shipped config (sim backend, real time),
    pointed at a loopback port where no B2 listens
    WHEN run under a notify socket with WATCHDOG_USEC=1 s
    THEN B1 still reports READY=1 (it holds the vehicle and keeps retrying B2, as the unit's
    comment says), WATCHDOG=1 keeps coming from its loop, SIGSTOP silences it, SIGCONT resumes
    it, and SIGTERM ends it cleanly, leaving its truth records and nothing running."""
    telemetry = tmp_path / "logs-auh-b1"
    service = staged_service(
        "b1",
        tmp_path,
        staged,
        notify_listener,
        connect=f"tcp://127.0.0.1:{free_tcp_port()}",
        state_dir=str(tmp_path / "state-auh-b1"),
        telemetry_dir=str(telemetry),
    )
    check_supervision(service, notify_listener)
    assert (telemetry / "truth.json").is_file(), service.log()
