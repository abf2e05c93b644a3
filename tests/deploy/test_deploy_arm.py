"""B1 on ARMv7, emulated: Debian bookworm's armhf python3.11, python3-msgpack, python3-zmq and
python3-numpy, unpacked by deploy.rootfs and run with ``qemu-arm-static -L ROOT``.

The staged B1 wheel (unpacked, on PYTHONPATH) must import with those exact libraries and without
numpy, numba or the simulator; the codec must round-trip on ARM; and B1 under emulation, with the
sim backend standing in for the vehicle, must fly ``paper-p2p`` to the end against a host
``auh-b2`` without a collision, over CURVE as deployed (so the CURVE calls B1 makes exist in
Debian's python3-zmq 24.0.1 and its libzmq has CURVE).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from deploy_helpers import (
    NotifyListener,
    Service,
    local_config,
    service_env,
    staged_wheel,
    wait_for_message,
)

from deploy import keys, rootfs
from sim.supervisor import ANY_LOOPBACK_PORT, ready_endpoint

pytestmark = [pytest.mark.arm, pytest.mark.slow]

QEMU = shutil.which(rootfs.ARMHF.qemu)
FLIGHT_TIMEOUT_S = 540.0
"""paper-p2p under emulation takes a few minutes on one core; past this something is wrong."""
B2_READY_TIMEOUT_S = 180.0
"""The B2 unit's TimeoutStartSec= (a cold numba JIT)."""


@pytest.fixture(scope="module")
def armhf_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The armhf userland (the .debs cached between runs); skipped only when it cannot be had."""
    if QEMU is None:
        pytest.skip("qemu-user-static is not installed (.ci/run installs it when run as root)")
    root = tmp_path_factory.mktemp("armhf-root")
    try:
        rootfs.build_rootfs(root, arch=rootfs.ARMHF)
    except rootfs.ArchiveUnreachable as exc:
        pytest.skip(f"the Debian archive cannot be reached: {exc}")
    return root


@pytest.fixture(scope="module")
def b1_site(staged: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The staged B1 wheel, unpacked: what pip would put in the board's venv."""
    site = tmp_path_factory.mktemp("b1-site")
    with zipfile.ZipFile(staged_wheel(staged["b1"])) as wheel:
        wheel.extractall(site)
    return site


def arm_python(root: Path, *args: str) -> list[str]:
    assert QEMU is not None
    return [QEMU, "-L", str(root), str(root / "usr/bin/python3.11"), *args]


def arm_env(site: Path, **extra: str) -> dict[str, str]:
    """Nothing of the host's Python reaches the emulated one: only the wheel on its path."""
    return service_env({"PYTHONPATH": str(site), **extra})


def test_b1_imports_on_armv7_with_debians_libraries(armhf_root: Path, b1_site: Path) -> None:
    """GIVEN Debian bookworm's armhf userland and the staged B1 wheel
    WHEN the probe runs under qemu-arm
    THEN the machine is armv7l with msgpack 1.0.3, pyzmq 24.0.1 and numpy 1.24.2; importing every
    module of protocol and controller_b1 pulls in no numpy, numba or sim (the hardware drivers,
    without their device libraries here, are skipped by name); and every message type
    round-trips through the codec."""
    result = subprocess.run(
        arm_python(armhf_root, str(Path(__file__).with_name("arm_probe.py"))),
        env=arm_env(b1_site),
        cwd=b1_site,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["machine"] == "armv7l"
    assert report["python"].startswith("3.11.")
    assert (report["msgpack"], report["pyzmq"], report["numpy"]) == ("1.0.3", "24.0.1", "1.24.2")
    assert report["b1"]["heavy"] == []
    assert report["b1"]["modules"] > 10
    # The driver modules need the device libraries a hardware release ships (its own test).
    assert report["b1"]["skipped"] == [
        "controller_b1.hardware.ardusub",
        "controller_b1.hardware.backend",
        "controller_b1.hardware.ping1d",
    ]
    assert report["round_trips"] and all(report["round_trips"].values()), report["round_trips"]


@pytest.fixture
def host_b2(tmp_path: Path) -> Iterator[tuple[str, Service]]:
    """A host ``auh-b2`` on a loopback port with the shipped CURVE config and fresh keys (made
    under ``tmp_path/keys``), started and ready (its endpoint, its process)."""
    key_dir = tmp_path / "keys"
    keys.generate(key_dir, ("b1", "b2"))
    config = local_config(
        "b2",
        tmp_path / "b2.toml",
        bind=ANY_LOOPBACK_PORT,
        secret_key=str(key_dir / "b2/b2.key_secret"),
        authorized_dir=str(key_dir / "b2/authorized"),
    )
    listener = NotifyListener(str(tmp_path / "b2-notify.sock"))
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "numba-cache"), "NOTIFY_SOCKET": listener.address}
    b2 = Service(
        [str(Path(sys.prefix) / "bin/auh-b2"), "--config", str(config)],
        service_env(env),
        tmp_path / "b2.log",
    )
    try:
        wait_for_message(listener, "READY=1", b2, B2_READY_TIMEOUT_S)
        endpoint = ready_endpoint(b2.log())
        assert endpoint is not None, b2.log()
        yield endpoint, b2
    finally:
        b2.stop()
        listener.close()


def test_b1_on_armv7_flies_paper_p2p_against_a_host_b2(
    armhf_root: Path, b1_site: Path, host_b2: tuple[str, Service], tmp_path: Path
) -> None:
    """GIVEN the staged B1 config (sim backend, CURVE with B1's fresh keys) pointed at a host
    CURVE auh-b2, not paced by the wall clock, and B1 from the staged wheel under qemu-arm
    WHEN B1 flies paper-p2p
    THEN it finishes the mission (exit 0) and the simulator's truth records 0 collisions."""
    endpoint, b2 = host_b2
    telemetry = tmp_path / "telemetry"
    config = local_config(
        "b1",
        tmp_path / "b1.toml",
        connect=endpoint,
        scenario="paper-p2p",
        realtime=False,
        state_dir=str(tmp_path / "state"),
        telemetry_dir=str(telemetry),
        secret_key=str(tmp_path / "keys/b1/b1.key_secret"),
        server_key=str(tmp_path / "keys/b1/b2.key"),
    )
    try:
        flight = subprocess.run(
            arm_python(armhf_root, "-m", "controller_b1", "--config", str(config)),
            env=arm_env(b1_site),
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=FLIGHT_TIMEOUT_S,
            check=False,
        )
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"B1 did not finish paper-p2p in {FLIGHT_TIMEOUT_S} s:\n{exc.stderr!r}")
    log = flight.stderr[-3000:]
    assert flight.returncode == 0, log
    assert b2.alive(), b2.log()
    truth = json.loads((telemetry / "truth.json").read_text())
    print(f"paper-p2p on armv7l: {truth}\n{log}")
    assert truth["collisions"] == 0, log
