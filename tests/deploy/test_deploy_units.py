"""The systemd units and example configs: systemd-analyze verify and security on the units as the
recipe installs them, what each unit must hold, and the configs as the boards load them."""

from __future__ import annotations

import re
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
from deploy_helpers import SOURCE, UnitFile

from avoider_b2.config import load_config as load_b2_config
from controller_b1.config import load_config as load_b1_config
from deploy import BOARDS

SECURITY_THRESHOLDS = {"b1": 1.7, "b2": 1.3}
"""Highest `systemd-analyze security` exposure each unit may score (0 = locked down, 10 =
unprotected): today's scores with systemd 252 (B1 1.5, B2 1.1) plus 0.2. What keeps them above 0
is what their jobs need: the network (a TCP link), AF_UNIX (sd_notify, journald), for B1 the
serial echo sounder (a device ACL and the dialout group) and for B2 writable-executable memory
(numba's JIT). Losing any one of the weighty protections (the dynamic user, the empty capability
set, the system call filter, the address family list) puts a unit over its threshold.
ProtectSystem=strict, PrivateTmp= and NoNewPrivileges= are implied by DynamicUser= and do not move
the score, so the unit test below checks them by name."""

SYSTEMD_ANALYZE = shutil.which("systemd-analyze")
needs_systemd_analyze = pytest.mark.skipif(
    SYSTEMD_ANALYZE is None, reason="systemd-analyze is not installed (.ci/run installs systemd)"
)


def unit_of(board: str) -> UnitFile:
    return UnitFile.parse((SOURCE / f"deploy/systemd/auh-{board}.service").read_text())


def analyze(*args: str) -> subprocess.CompletedProcess[str]:
    assert SYSTEMD_ANALYZE is not None
    return subprocess.run(
        [SYSTEMD_ANALYZE, *args], capture_output=True, text=True, timeout=120, check=False
    )


@needs_systemd_analyze
@pytest.mark.slow
@pytest.mark.parametrize("board", BOARDS)
def test_verify_reports_nothing(board: str, installed: Callable[[str], Path]) -> None:
    """GIVEN the unit installed by the recipe, whose ExecStart binary the recipe's venv provides
    WHEN systemd-analyze verify checks it under that root
    THEN it exits 0 and prints nothing at all (verify exits 0 on "ignoring" lines too)."""
    root = installed(board)
    result = analyze("verify", f"--root={root}", f"auh-{board}.service")
    assert (result.returncode, result.stdout + result.stderr) == (0, "")


@needs_systemd_analyze
@pytest.mark.slow
def test_verify_output_check_catches_an_ignored_key(installed: Callable[[str], Path]) -> None:
    """GIVEN a copy of the B1 unit with a misspelt key (WatchdogSecs=)
    WHEN verified the same way
    THEN systemd-analyze still exits 0 but prints the "ignoring" line the check above fails on."""
    root = installed("b1")
    typo = root / "etc/systemd/system/auh-b1-typo.service"
    text = (root / "etc/systemd/system/auh-b1.service").read_text()
    typo.write_text(text.replace("WatchdogSec=3\n", "WatchdogSecs=3\n"))
    try:
        result = analyze("verify", f"--root={root}", typo.name)
    finally:
        typo.unlink()
    assert result.returncode == 0
    # systemd 252 words it "Unknown key 'WatchdogSecs' in section [Service], ignoring."
    assert re.search(r"Unknown key.*WatchdogSecs.*ignoring", result.stderr), result.stderr


@needs_systemd_analyze
@pytest.mark.slow
@pytest.mark.parametrize("board", BOARDS)
def test_security_exposure_is_under_the_threshold(
    board: str, installed: Callable[[str], Path]
) -> None:
    """GIVEN the installed unit
    WHEN systemd-analyze security --offline=yes scores it, with --threshold at our limit
    THEN the overall exposure is within the board's threshold and the command agrees (exit 0)."""
    root = installed(board)
    threshold = round(SECURITY_THRESHOLDS[board] * 10)  # systemd counts tenths
    result = analyze(
        "security", "--offline=yes", f"--root={root}", f"--threshold={threshold}",
        f"auh-{board}.service",
    )  # fmt: skip
    match = re.search(
        rf"Overall exposure level for auh-{board}\.service: (\d+\.\d+)", result.stdout
    )
    assert match, result.stdout + result.stderr
    exposure = float(match.group(1))
    print(f"auh-{board}.service exposure {exposure}")
    assert exposure <= SECURITY_THRESHOLDS[board]
    assert result.returncode == 0


@pytest.mark.parametrize("board", BOARDS)
def test_units_start_supervise_and_harden_as_designed(board: str) -> None:
    """GIVEN each unit file
    WHEN its keys are read
    THEN it is a notify service with a watchdog, restarts on failure within start limits, waits
    for the network, runs the recipe's venv with /etc/auh config, and keeps the hardening that
    the security score does not weigh on its own."""
    unit = unit_of(board)
    assert unit.one("Service.Type") == "notify"
    assert unit.one("Service.NotifyAccess") == "main"
    assert unit.one("Service.ExecStart") == (
        f"/opt/auh/current/venv/bin/auh-{board} --config /etc/auh/{board}.toml"
    )
    assert int(unit.one("Service.WatchdogSec")) > 0
    assert unit.one("Service.Restart") == "on-failure"
    assert int(unit.one("Service.RestartSec")) > 0
    assert int(unit.one("Unit.StartLimitBurst")) > 1
    assert int(unit.one("Unit.StartLimitIntervalSec")) > int(unit.one("Service.RestartSec"))
    assert unit.one("Unit.Wants") == "network-online.target"
    assert unit.one("Unit.After") == "network-online.target"
    assert unit.one("Install.WantedBy") == "multi-user.target"
    for key, value in (
        ("DynamicUser", "yes"),
        ("NoNewPrivileges", "yes"),
        ("ProtectSystem", "strict"),
        ("ProtectHome", "yes"),
        ("PrivateTmp", "yes"),
        ("CapabilityBoundingSet", ""),
        ("LogsDirectory", f"auh-{board}"),
    ):
        assert unit.one(f"Service.{key}") == value, key


def test_b2_gives_numba_a_cache_that_survives_restarts() -> None:
    """GIVEN the B2 unit WHEN read THEN NUMBA_CACHE_DIR is the directory CacheDirectory= makes,
    and the start timeout leaves minutes for a cold JIT (and is far above the watchdog)."""
    unit = unit_of("b2")
    assert unit.one("Service.CacheDirectory") == "auh-b2"
    assert unit.environment()["NUMBA_CACHE_DIR"] == "/var/cache/auh-b2"
    assert int(unit.one("Service.TimeoutStartSec")) >= 120
    assert unit.get("Service.MemoryDenyWriteExecute") == []


def test_b1_can_reach_a_serial_echo_sounder_and_keeps_its_state() -> None:
    """GIVEN the B1 unit WHEN read THEN the serial devices are allowed (dialout group and device
    ACLs for on-board and USB UARTs), mission progress has its StateDirectory, and the pinning and
    real-time policy are set by systemd with the process unable to raise them itself."""
    unit = unit_of("b1")
    assert unit.one("Service.SupplementaryGroups") == "dialout"
    assert unit.one("Service.DevicePolicy") == "closed"
    assert unit.get("Service.DeviceAllow") == ["char-ttymxc rw", "char-ttyUSB rw", "char-ttyACM rw"]
    assert unit.one("Service.StateDirectory") == "auh-b1"
    assert unit.one("Service.CPUAffinity") == "3"
    assert unit.one("Service.CPUSchedulingPolicy") == "fifo"
    assert unit.one("Service.RestrictRealtime") == "yes"
    assert unit.one("Service.MemoryDenyWriteExecute") == "yes"


def test_example_configs_load_and_agree_with_the_units() -> None:
    """GIVEN the shipped b1.toml and b2.toml
    WHEN loaded by the boards' own config loaders
    THEN both load; B1 connects to exactly the endpoint B2 binds; B1's state and telemetry go to
    the directories its unit's StateDirectory= and LogsDirectory= create."""
    b1 = load_b1_config(SOURCE / "deploy/config/b1.toml")
    b2 = load_b2_config(SOURCE / "deploy/config/b2.toml")
    assert b1.connect == b2.bind
    assert b1.connect.startswith("tcp://192.168.")
    assert b1.backend == "sim"
    unit = unit_of("b1")
    assert b1.state_dir == "/var/lib/" + unit.one("Service.StateDirectory")
    assert b1.telemetry_dir == "/var/log/" + unit.one("Service.LogsDirectory")


def test_deployed_link_is_curve_with_the_unit_handing_over_each_secret_key() -> None:
    """GIVEN the shipped configs and units
    WHEN read
    THEN both boards use CURVE with keys under /etc/auh/keys/; each unit's LoadCredential= copies
    exactly the secret key its config names, under that file's name (where the service looks);
    B1 pins B2's public key; B2 binds one address, not a wildcard."""
    b1 = load_b1_config(SOURCE / "deploy/config/b1.toml")
    b2 = load_b2_config(SOURCE / "deploy/config/b2.toml")
    assert (b1.security.mode, b2.security.mode) == ("curve", "curve")
    assert b1.security.server_key == "/etc/auh/keys/b2.key"
    assert b2.security.authorized_dir == "/etc/auh/keys/authorized"
    for board, secret_key in (("b1", b1.security.secret_key), ("b2", b2.security.secret_key)):
        assert secret_key == f"/etc/auh/keys/{board}.key_secret"
        name = secret_key.rsplit("/", 1)[1]
        assert unit_of(board).one("Service.LoadCredential") == f"{name}:{secret_key}"
    host = b2.bind.removeprefix("tcp://").rpartition(":")[0]
    assert host not in ("*", "0.0.0.0", "::", "[::]")
