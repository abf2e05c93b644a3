"""The CURVE link with real processes and real sockets: a CURVE auh-b2 refuses strangers and
plaintext, a B1 with the wrong server key holds, and a CURVE B1 flies a mission to the end."""

from __future__ import annotations

import json
import re
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zmq
from secrun import LoggedProcess, b1_argv, b1_config, b2_config, start_b2

from deploy import keys
from protocol import Hello, Welcome, decode, encode, security
from protocol.transport import dealer
from sim.supervisor import ANY_LOOPBACK_PORT

pytestmark = [pytest.mark.security, pytest.mark.slow]

NO_REPLY_WAIT_S = 2.0
"""How long a refused client listens for a reply that must not come (a WELCOME on loopback
comes within milliseconds once B2 is ready)."""


@pytest.fixture(scope="module")
def key_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The boards' keys, plus a stranger's pair B2 does not know."""
    out = tmp_path_factory.mktemp("keys")
    keys.generate(out / "boards", ("b1", "b2"))
    keys.generate(out / "stranger", ("b1", "b2"))
    return out


@pytest.fixture(scope="module")
def curve_b2(
    key_dir: Path, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[tuple[LoggedProcess, str]]:
    """One CURVE auh-b2 for the module that allows only the boards' B1 key."""
    work = tmp_path_factory.mktemp("b2")
    config = b2_config(work / "b2.toml", key_dir / "boards")
    b2, endpoint = start_b2(config, work / "b2.log")
    try:
        yield b2, endpoint
    finally:
        b2.stop()


def hello_frame() -> bytes:
    return encode(Hello(1, time.monotonic_ns(), "probe", 1.0, 2.0, 15.0, 360, 30.0))


def ask_once(endpoint: str, curve: security.ClientCurve | None) -> list[object]:
    """Send one HELLO from a DEALER (CURVE with ``curve``, else plaintext) and return every
    message that comes back within NO_REPLY_WAIT_S.

    The send never blocks: once a refused handshake has closed the connection, libzmq does not
    reconnect, the DEALER has no pipe left, and a blocking send would wait forever. A HELLO
    that cannot even be queued gets no reply either."""
    context = zmq.Context()
    sock = dealer(context, endpoint, curve=curve)
    try:
        try:
            sock.send(hello_frame(), zmq.NOBLOCK)
        except zmq.Again:
            return []
        replies: list[object] = []
        deadline = time.monotonic() + NO_REPLY_WAIT_S
        while (left_s := deadline - time.monotonic()) > 0:
            if sock.poll(int(left_s * 1000) + 1):
                replies.append(decode(sock.recv()))
                break
        return replies
    finally:
        sock.close(0)
        context.term()


def test_an_allowed_key_is_welcomed_and_an_unknown_key_gets_nothing_and_is_logged(
    curve_b2: tuple[LoggedProcess, str], key_dir: Path
) -> None:
    """GIVEN a CURVE B2 allowing only the boards' B1 key
    WHEN the boards' B1 key says HELLO, then a stranger's key pinned to the right server key
    THEN the first gets a WELCOME, the second gets no reply at all, and B2's log names the
    stranger's refused key and says it gets no reply."""
    b2, endpoint = curve_b2
    boards, stranger = key_dir / "boards", key_dir / "stranger"
    allowed = security.client_curve(boards / "b1/b1.key_secret", boards / "b1/b2.key")
    replies = ask_once(endpoint, allowed)
    assert len(replies) == 1 and isinstance(replies[0], Welcome), replies
    unknown = security.client_curve(stranger / "b1/b1.key_secret", boards / "b1/b2.key")
    assert ask_once(endpoint, unknown) == []
    refusal = b2.wait_for(r"WARNING refused client key=(\S+) address=127\.0\.0\.1: (.*)", 10.0)
    assert refusal.group(1) == unknown.public_key.decode()
    assert refusal.group(2).startswith("key not allowed; it gets no reply")
    assert allowed.public_key.decode() not in b2.log().split("READY", 1)[1]


def test_a_plaintext_client_gets_no_reply_from_a_curve_b2(
    curve_b2: tuple[LoggedProcess, str],
) -> None:
    """GIVEN a CURVE B2 WHEN a plaintext DEALER on loopback says HELLO THEN no reply comes
    (the handshake never completes, so the frame never reaches B2's service)."""
    _, endpoint = curve_b2
    assert ask_once(endpoint, None) == []


def test_a_b1_given_the_wrong_server_key_refuses_to_proceed_and_holds(
    curve_b2: tuple[LoggedProcess, str], key_dir: Path, tmp_path: Path
) -> None:
    """GIVEN a real auh-b1 with the boards' B1 key but a stranger's key pinned as B2's
    WHEN it runs against the CURVE B2 for a few HELLO periods
    THEN it is never welcomed, holds, and logs that the CURVE handshake is not completing with
    failed handshakes counted and the server key to check; SIGTERM then ends it cleanly (exit 0),
    saying the mission never started, without a single step flown."""
    _, endpoint = curve_b2
    boards, stranger = key_dir / "boards", key_dir / "stranger"
    config = b1_config(
        tmp_path / "b1.toml",
        endpoint,
        boards / "b1/b1.key_secret",
        stranger / "b1/b2.key",
        extra=f'telemetry_dir = "{tmp_path / "telemetry"}"\n[failsafe]\nhello_period_s = 0.2\n',
    )
    b1 = LoggedProcess(b1_argv(config), tmp_path / "b1.log")
    try:
        line = b1.wait_for(r"ERROR CURVE handshake with B2 at (\S+) not completing: .*", 60.0)
        assert line.group(1) == endpoint
        counts = re.search(
            r"(\d+) HELLOs unanswered, \d+ connections, (\d+) handshakes failed", line.group(0)
        )
        assert counts is not None and int(counts.group(1)) >= 5 and int(counts.group(2)) >= 1
        assert f"check security.server_key ({stranger / 'b1/b2.key'})" in line.group(0)
        assert line.group(0).endswith("refusing to proceed: holding")
        assert b1.proc.poll() is None
    finally:
        code = b1.stop()
    log = b1.log()
    assert code == 0, log
    assert "waiting for B2 at" in log
    assert "welcomed us" not in log
    assert "stopped while waiting for B2 at" in log and "the mission never started" in log
    # Lockstep: never welcomed, so the simulation never took a step (nothing moved, no row).
    trajectory = (tmp_path / "telemetry/trajectory.csv").read_text().splitlines()
    assert trajectory[1:] == []


def test_a_curve_b1_flies_paper_p2p_to_the_end_against_a_curve_b2(
    curve_b2: tuple[LoggedProcess, str], key_dir: Path, tmp_path: Path
) -> None:
    """GIVEN a real auh-b1 with the boards' keys against the CURVE B2 (sim backend, lockstep)
    WHEN it flies paper-p2p
    THEN it is welcomed, finishes the mission (exit 0) and the truth records 0 collisions."""
    _, endpoint = curve_b2
    boards = key_dir / "boards"
    telemetry = tmp_path / "telemetry"
    config = b1_config(
        tmp_path / "b1.toml",
        endpoint,
        boards / "b1/b1.key_secret",
        boards / "b1/b2.key",
        extra=f'telemetry_dir = "{telemetry}"\n',
    )
    done = subprocess.run(
        b1_argv(config), capture_output=True, text=True, timeout=300, start_new_session=True
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "B2 welcomed us" in done.stderr
    assert "CURVE handshake" not in done.stderr
    truth = json.loads((telemetry / "truth.json").read_text())
    assert truth["collisions"] == 0, truth
    mission = json.loads((telemetry / "mission.json").read_text())
    assert mission["completed"] is True, mission


def test_a_refused_b1_is_welcomed_once_b2_restarts_allowing_its_key(
    key_dir: Path, tmp_path: Path
) -> None:
    """GIVEN a CURVE B2 whose allow list lacks the boards' B1 key, and a real auh-b1 with that key
    WHEN B1 has been refused, then B2 restarts on the same port allowing the key (a key rotation
    done on B2 after B1)
    THEN B1, which held meanwhile, is welcomed by the new B2 without being restarted (libzmq
    does not retry a refused connection, so B1 opens a fresh socket after a failed handshake)."""
    boards, stranger = key_dir / "boards", key_dir / "stranger"
    refusing = tmp_path / "b2-refusing.toml"
    refusing.write_text(
        f'bind = "{ANY_LOOPBACK_PORT}"\n\n[security]\n'
        f'secret_key = "{boards / "b2/b2.key_secret"}"\n'
        f'authorized_dir = "{stranger / "b2/authorized"}"\n'
    )
    b2, bind = start_b2(refusing, tmp_path / "b2-refusing.log")
    config = b1_config(
        tmp_path / "b1.toml",
        bind,
        boards / "b1/b1.key_secret",
        boards / "b1/b2.key",
        extra="[failsafe]\nhello_period_s = 0.2\n",
    )
    b1 = LoggedProcess(b1_argv(config), tmp_path / "b1.log")
    try:
        try:
            b1.wait_for(r"CURVE handshake with B2 at \S+ not completing", 60.0)
            b2.wait_for(r"refused client key=\S+", 10.0)
        finally:
            b2.stop()
        b2, _ = start_b2(b2_config(tmp_path / "b2.toml", boards, bind), tmp_path / "b2.log")
        try:
            b1.wait_for(r"B2 welcomed us", 60.0)
            assert b1.proc.poll() is None
        finally:
            b2.stop()
    finally:
        assert b1.stop() == 0, b1.log()
