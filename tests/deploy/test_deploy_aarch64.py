"""B2 on aarch64, emulated: Debian bookworm's arm64 python3.11, unpacked by deploy.rootfs, with
PyPI's aarch64 wheels of numba, numpy, pyzmq and msgpack, run with ``qemu-aarch64-static -L ROOT``.

The staged B2 wheel is installed with its ``b2`` extra into a site directory for that Python, as
pip would install it on the Jetson. From that site B2 must import on aarch64; compile its kernels
into ``NUMBA_CACHE_DIR`` set as its unit sets it, and on a second start load them from there,
sooner, saying so; and serve a host B1 flying ``paper-p2p`` so that ``trajectory.csv`` is byte for
byte the one flown against a host (x86) B2 (in lockstep B1 takes no step before B2's WELCOME, so
how long an emulated B2 takes to answer its first HELLO changes nothing).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import time
from importlib.metadata import distributions
from pathlib import Path

import pytest
from deploy_helpers import NotifyListener, Service, UnitFile, service_env, staged_wheel

from deploy import rootfs
from sim.sil import RunOptions, b1_command, b2_command
from sim.supervisor import ANY_LOOPBACK_PORT

pytestmark = [pytest.mark.arm, pytest.mark.slow]

ARCH = rootfs.ARM64
QEMU = shutil.which(ARCH.qemu)
B2_READY_TIMEOUT_S = 180.0
"""The B2 unit's TimeoutStartSec= (a cold numba JIT; about 50 s emulated here)."""
FLIGHT_TIMEOUT_S = 300.0
"""paper-p2p takes seconds against either B2 (lockstep); past this something is wrong."""
LOCKSTEP_STALL_S = 120.0
"""B1's wall-time limit on one answer. Its default, 5 s, is for a B2 on its own core; an emulated
B2 on a shared two-core host can take longer over one decision, and B1 would then fly the
failsafe rather than B2's heading, and the two trajectories would part for that alone."""
PROBE = """
import json, platform, sys
import avoider_b2, msgpack, numba, numpy, zmq
print(json.dumps({"machine": platform.machine(), "python": platform.python_version(),
    "avoider_b2": avoider_b2.__file__, "numba": numba.__version__, "numpy": numpy.__version__,
    "pyzmq": zmq.__version__, "msgpack": ".".join(map(str, msgpack.version))}))
"""
CACHE_LINE = re.compile(r"kernels: (\d+) loaded from the numba cache, (\d+) compiled")


@pytest.fixture(scope="module")
def arm64_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The arm64 userland (the .debs cached between runs); skipped only when it cannot be had."""
    if QEMU is None:
        pytest.skip("qemu-user-static is not installed (.ci/run installs it when run as root)")
    root = tmp_path_factory.mktemp("arm64-root")
    try:
        rootfs.build_rootfs(root, arch=ARCH)
    except rootfs.ArchiveUnreachable as exc:
        pytest.skip(f"the Debian archive cannot be reached: {exc}")
    return root


@pytest.fixture(scope="module")
def b2_site(staged: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The staged B2 wheel and its ``b2`` extra, as aarch64 wheels (cached between runs),
    installed for the userland's Python: what pip would put in the Jetson's venv."""
    site = tmp_path_factory.mktemp("b2-site")
    try:
        rootfs.install_wheels(site, [f"{staged_wheel(staged['b2'])}[b2]"], arch=ARCH)
    except rootfs.ArchiveUnreachable as exc:
        pytest.skip(f"PyPI cannot be reached: {exc}")
    return site


def arm64_python(root: Path, *args: str) -> list[str]:
    assert QEMU is not None
    return [QEMU, "-L", str(root), str(root / f"usr/bin/python{rootfs.PYTHON_VERSION}"), *args]


def unit_environment(staged: dict[str, Path], scratch: Path) -> dict[str, str]:
    """The staged B2 unit's Environment=, its paths moved under ``scratch`` (where the
    CacheDirectory= it names would be); NUMBA_CACHE_DIR must be among them."""
    unit = UnitFile.parse((staged["b2"] / "etc/systemd/system/auh-b2.service").read_text())
    env = unit.environment()
    assert env["NUMBA_CACHE_DIR"] == f"/var/cache/{unit.one('Service.CacheDirectory')}"
    return {
        name: str(scratch / value.lstrip("/")) if value.startswith("/") else value
        for name, value in env.items()
    }


def start_b2(argv: list[str], env: dict[str, str], log: Path) -> tuple[Service, str, float]:
    """Start B2 under a notify socket of its own; (the service, its endpoint, seconds to the
    READY=1 it sends systemd). Stops the service if it never gets ready."""
    listener = NotifyListener(str(log.with_suffix(".notify")))
    started = time.monotonic()
    service = Service(argv, service_env({**env, "NOTIFY_SOCKET": listener.address}), log)
    try:
        deadline = started + B2_READY_TIMEOUT_S
        while "READY=1" not in [m for msg in listener.received for m in msg.splitlines()]:
            if listener.recv(0.2) is None:
                assert service.alive(), f"B2 exited ({service.proc.returncode}):\n{service.log()}"
                assert time.monotonic() < deadline, f"no READY=1 in time:\n{service.log()}"
        ready_s = time.monotonic() - started
    except BaseException:
        service.stop()
        raise
    finally:
        listener.close()
    (endpoint,) = re.findall(r"READY bind=(\S+)", service.log())
    return service, endpoint, ready_s


def kernel_cache_use(service: Service) -> tuple[int, int]:
    """(kernels loaded from the cache, compiled) as B2 logged them at start-up."""
    found = CACHE_LINE.findall(service.log())
    assert len(found) == 1, service.log()
    loaded, compiled = found[0]
    return int(loaded), int(compiled)


def fly_paper_p2p(endpoint: str, out_dir: Path) -> bytes:
    """A host B1 flies paper-p2p (seed 1, lockstep) against ``endpoint``; its trajectory.csv."""
    out_dir.mkdir(parents=True, exist_ok=True)
    config = out_dir.parent / f"b1-{out_dir.name}.toml"
    config.write_text(f"[failsafe]\nlockstep_stall_s = {LOCKSTEP_STALL_S}\n")
    options = RunOptions(
        scenario="paper-p2p", out_dir=out_dir, seed=1, log_level="warning", b1_config=config
    )
    argv = b1_command(options, endpoint)
    flight = subprocess.run(
        argv, capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S, check=False
    )
    assert flight.returncode == 0, flight.stderr[-3000:]
    truth = json.loads((out_dir / "truth.json").read_text())
    assert truth["collisions"] == 0, truth
    return (out_dir / "trajectory.csv").read_bytes()


def test_b2_imports_on_aarch64_from_the_staged_wheel(
    arm64_root: Path, b2_site: Path, staged: dict[str, Path]
) -> None:
    """GIVEN Debian bookworm's arm64 userland and the staged B2 wheel installed with its b2 extra
    WHEN a probe imports B2 and its libraries under qemu-aarch64
    THEN the machine is aarch64 with Python 3.11, avoider_b2 comes from the installed wheel (not
    the source tree), and numba, numpy, pyzmq and msgpack are the aarch64 wheels' releases."""
    result = subprocess.run(
        arm64_python(arm64_root, "-c", PROBE),
        env=service_env({"PYTHONPATH": str(b2_site)}),
        cwd=b2_site.parent,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["machine"] == "aarch64"
    assert report["python"].startswith(f"{rootfs.PYTHON_VERSION}.")
    assert Path(report["avoider_b2"]).is_relative_to(b2_site)
    installed = {d.name: d.version for d in distributions(path=[str(b2_site)])}
    assert installed["auh-ccpp"] == staged_wheel(staged["b2"]).name.split("-")[1]
    libraries = ("numba", "numpy", "pyzmq", "msgpack")
    assert {name: installed[name] for name in libraries} == {
        name: report[name] for name in libraries
    }


def test_b2_on_aarch64_loads_its_cache_and_steers_paper_p2p_as_on_x86(
    arm64_root: Path, b2_site: Path, staged: dict[str, Path], tmp_path: Path
) -> None:
    """GIVEN the staged B2 under qemu-aarch64 (``python -m avoider_b2 --plaintext``) with
    NUMBA_CACHE_DIR where its unit puts it, empty
    WHEN it starts, is stopped and starts again, and a host B1 flies paper-p2p against the second
    start; then the same flight against a host (x86) B2
    THEN the first start compiles every kernel and loads none; the second loads them from the
    cache, compiles none and is READY sooner; and both trajectories are byte-identical once B1
    leaves its initial hold, times counted from there."""
    env = {**unit_environment(staged, tmp_path), "PYTHONPATH": str(b2_site)}
    timings = {}
    emulated = b""
    for start in ("cold", "warm"):
        argv = arm64_python(arm64_root, *b2_command(ANY_LOOPBACK_PORT)[1:])
        b2, endpoint, timings[start] = start_b2(argv, env, tmp_path / f"b2-{start}.log")
        try:
            cache_use = kernel_cache_use(b2)
            if start == "cold":
                assert cache_use[0] == 0 and cache_use[1] > 0, b2.log()
                assert any(Path(env["NUMBA_CACHE_DIR"]).rglob("*.nbi")), "nothing was cached"
                continue
            assert cache_use[0] > 0 and cache_use[1] == 0, b2.log()
            emulated = fly_paper_p2p(endpoint, tmp_path / "aarch64")
            assert b2.alive(), b2.log()
        finally:
            b2.stop()
    print(
        f"emulated B2, start to READY=1: cold {timings['cold']:.1f} s, warm {timings['warm']:.1f} s"
    )
    assert timings["warm"] < timings["cold"], timings

    host_env = {"NUMBA_CACHE_DIR": str(tmp_path / "host-cache")}
    host_b2, endpoint, _ = start_b2(
        b2_command(ANY_LOOPBACK_PORT), host_env, tmp_path / "b2-host.log"
    )
    try:
        host = fly_paper_p2p(endpoint, tmp_path / "x86")
    finally:
        host_b2.stop()
    # Compared by a helper: pytest's own rendering of two long unequal lists takes minutes.
    parted = first_difference(emulated.splitlines(), host.splitlines())
    assert parted is None, f"trajectory.csv is not x86's: {parted}"


def first_difference(ours: list[bytes], theirs: list[bytes]) -> str | None:
    """Where two trajectories part: the first differing row of each; None if they are equal."""
    for number, (a, b) in enumerate(zip(ours, theirs, strict=False)):
        if a != b:
            return f"row {number}: aarch64 {a.decode()!r}, x86 {b.decode()!r}"
    if len(ours) != len(theirs):
        return f"one is a prefix of the other ({len(ours)} and {len(theirs)} rows)"
    return None
