"""The real ``auh-b2`` process over loopback TCP: READY, the protocol, bad frames, signals.

One process serves most tests (module fixture), so a cold numba cache is paid once; the kernels
are cached next to the package, so later runs start warm.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import zmq
from b2_world import Circle, decide, hello, sweep

from protocol import Error, Heading, Welcome, decode, encode
from protocol.transport import dealer
from sim.processes import LoggedProcess, NotifyListener

pytestmark = pytest.mark.slow

READY = re.compile(r"^auh-b2 INFO READY bind=(tcp://127\.0\.0\.1:(\d+)) security=plaintext$")
START_TIMEOUT_S = 300.0  # a cold numba cache on a busy 2-core machine


def start_b2(log_path: Path, *args: str, env: dict[str, str] | None = None) -> LoggedProcess:
    """``python -m avoider_b2 ARGS`` in its own process group, its stderr (the log) in
    ``log_path`` and its stdout discarded, so every line of the file is a log line."""
    argv = [sys.executable, "-m", "avoider_b2", *args]
    return LoggedProcess(argv, log_path, env=env, stdout=subprocess.DEVNULL)


def wait_ready(process: LoggedProcess) -> str:
    """The endpoint of auh-b2's READY line (the whole line must have the contract's form)."""
    return process.wait_for(READY, START_TIMEOUT_S).group(1)


@pytest.fixture(scope="module")
def notify() -> Iterator[NotifyListener]:
    listener = NotifyListener()
    yield listener
    listener.close()


@pytest.fixture(scope="module")
def b2(
    notify: NotifyListener, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[tuple[LoggedProcess, str]]:
    env = dict(os.environ, NOTIFY_SOCKET=notify.address, WATCHDOG_USEC="200000")
    env.pop("WATCHDOG_PID", None)
    log_path = tmp_path_factory.mktemp("b2") / "b2.log"
    args = ("--bind", "tcp://127.0.0.1:0", "--plaintext", "--log-level", "debug")
    with start_b2(log_path, *args, env=env) as process:
        yield process, wait_ready(process)


@pytest.fixture
def link(b2: tuple[LoggedProcess, str]) -> Iterator[zmq.Socket]:
    context = zmq.Context()
    sock = dealer(context, b2[1])
    try:
        yield sock
    finally:
        sock.close(0)
        context.term()


def _request(sock: zmq.Socket, frame: bytes) -> object:
    sock.send(frame)
    assert sock.poll(10_000), "no reply from auh-b2 within 10 s"
    return decode(sock.recv())


def test_ready_names_the_real_port_and_systemd_hears_ready_then_watchdog(
    b2: tuple[LoggedProcess, str], notify: NotifyListener
) -> None:
    """GIVEN auh-b2 started with --bind tcp://127.0.0.1:0, $NOTIFY_SOCKET and a 0.2 s watchdog
    WHEN it is up
    THEN its READY line names the port it really bound (not 0), systemd got READY=1 and then
    WATCHDOG=1 pings from the idle loop, and every log line starts with "auh-b2 "."""
    process, endpoint = b2
    assert int(endpoint.rsplit(":", 1)[1]) > 0
    states = notify.wait_for(3)
    assert states[0].startswith("READY=1")
    assert states[1:3] == ["WATCHDOG=1", "WATCHDOG=1"]
    assert all(line.startswith("auh-b2 ") for line in process.lines())


def test_hello_ranges_decide_over_tcp_answers_the_right_seq(link: zmq.Socket) -> None:
    """GIVEN a DEALER connected to auh-b2
    WHEN it sends HELLO seq 1, RANGES seq 2 (a post 8 m ahead) and DECIDE seq 77
    THEN WELCOME answers 1 and HEADING answers 77, avoiding the post."""
    welcome = _request(link, encode(hello(seq=1)))
    assert isinstance(welcome, Welcome) and welcome.answers == 1
    link.send(encode(sweep(0.0, 0.0, [Circle(0.0, 8.0, 1.0)], seq=2)))
    heading = _request(link, encode(decide(0.0, 0.0, 0.0, 60.0, seq=77)))
    assert isinstance(heading, Heading) and heading.answers == 77
    assert heading.mode == "avoiding" and heading.heading_deg is not None


def test_a_garbage_frame_gets_an_error_and_the_next_request_is_served(link: zmq.Socket) -> None:
    """GIVEN a session over TCP
    WHEN the client sends bytes that are not msgpack, then DECIDE seq 78
    THEN the first gets ERROR bad_frame "frame: not msgpack (...)", the second its HEADING."""
    assert isinstance(_request(link, encode(hello(seq=1))), Welcome)
    error = _request(link, b"\xc1 not a frame")
    assert isinstance(error, Error) and error.code == "bad_frame" and error.answers is None
    assert error.message.startswith("frame: not msgpack")
    heading = _request(link, encode(decide(0.0, 0.0, 0.0, 60.0, seq=78)))
    assert isinstance(heading, Heading) and heading.answers == 78


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_signal_closes_and_exits_0_leaving_no_process(
    b2: tuple[LoggedProcess, str], signum: signal.Signals, tmp_path: Path
) -> None:
    """GIVEN a second auh-b2 (warm cache by now) serving on its own port
    WHEN it gets SIGTERM (or SIGINT)
    THEN it logs why it stopped, exits 0, its process is gone and its port is free again."""
    with start_b2(tmp_path / "b2.log", "--bind", "tcp://127.0.0.1:0", "--plaintext") as process:
        endpoint = wait_ready(process)
        os.kill(process.proc.pid, signum)
        assert process.proc.wait(timeout=10) == 0
    assert process.lines()[-1] == f"auh-b2 INFO stopped on {signum.name}"
    with pytest.raises(ProcessLookupError):
        os.kill(process.proc.pid, 0)
    port = int(endpoint.rsplit(":", 1)[1])
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", port))


def test_a_config_error_exits_2_naming_the_key_before_binding(tmp_path: Path) -> None:
    """GIVEN a config with a misspelt key
    WHEN auh-b2 starts with it THEN it prints the ConfigError naming the key and exits 2,
    without ever saying READY."""
    config = tmp_path / "b2.toml"
    config.write_text("[grid]\ncell_size = 0.5\n")
    done = subprocess.run(
        [sys.executable, "-m", "avoider_b2", "--config", str(config)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == f"auh-b2 ERROR config: {config}: grid.cell_size: unknown key"
