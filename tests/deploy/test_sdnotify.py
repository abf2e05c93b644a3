"""protocol.sdnotify.Notifier against a real AF_UNIX datagram socket, as systemd listens."""

from __future__ import annotations

import os
import uuid
from pathlib import Path

from deploy_helpers import NotifyListener

from protocol.sdnotify import Notifier


def test_ready_arrives_on_a_path_socket(notify_listener: NotifyListener) -> None:
    """GIVEN NOTIFY_SOCKET naming a bound datagram socket
    WHEN the notifier sends READY with a status, then WATCHDOG and STOPPING
    THEN each arrives as its own datagram with exactly systemd's KEY=VALUE lines."""
    notifier = Notifier({"NOTIFY_SOCKET": notify_listener.address})
    try:
        assert notifier.enabled
        assert notifier.ready("serving tcp://127.0.0.1:5555")
        assert notifier.watchdog()
        assert notifier.stopping()
    finally:
        notifier.close()
    assert notify_listener.recv(5.0) == "READY=1\nSTATUS=serving tcp://127.0.0.1:5555"
    assert notify_listener.recv(5.0) == "WATCHDOG=1"
    assert notify_listener.recv(5.0) == "STOPPING=1"


def test_ready_without_status_is_one_line(notify_listener: NotifyListener) -> None:
    """GIVEN a bound notify socket WHEN ready() has no status THEN the datagram is 'READY=1'."""
    notifier = Notifier({"NOTIFY_SOCKET": notify_listener.address})
    try:
        assert notifier.ready()
    finally:
        notifier.close()
    assert notify_listener.recv(5.0) == "READY=1"


def test_abstract_address() -> None:
    """GIVEN NOTIFY_SOCKET='@name' (systemd's spelling of an abstract socket)
    WHEN the notifier sends READY=1
    THEN it arrives on the abstract socket '\\0name', and nothing is created in the filesystem."""
    name = f"@auh-test-{uuid.uuid4().hex}"
    listener = NotifyListener(name)
    try:
        notifier = Notifier({"NOTIFY_SOCKET": name})
        try:
            assert notifier.ready()
        finally:
            notifier.close()
        assert listener.recv(5.0) == "READY=1"
        assert not Path(name).exists()
    finally:
        listener.close()


def test_no_notify_socket_is_a_no_op() -> None:
    """GIVEN no NOTIFY_SOCKET (started outside systemd)
    WHEN every kind of message is sent
    THEN each call reports False, no socket is opened, and the watchdog interval is None."""
    notifier = Notifier({})
    assert not notifier.enabled
    assert notifier.watchdog_s is None
    assert (notifier.ready(), notifier.watchdog(), notifier.stopping()) == (False, False, False)
    assert notifier._sock is None


def test_socket_gone_is_reported_not_raised(tmp_path: Path) -> None:
    """GIVEN NOTIFY_SOCKET naming a path nobody listens on (systemd restarted, socket gone)
    WHEN READY=1 is sent
    THEN send reports False instead of raising, so the service loop keeps running."""
    notifier = Notifier({"NOTIFY_SOCKET": str(tmp_path / "absent.sock")})
    try:
        assert notifier.enabled
        assert notifier.ready() is False
    finally:
        notifier.close()


def test_watchdog_interval_from_watchdog_usec() -> None:
    """GIVEN WATCHDOG_USEC=3000000 and no WATCHDOG_PID WHEN read THEN the interval is 3.0 s."""
    assert Notifier({"WATCHDOG_USEC": "3000000"}).watchdog_s == 3.0


def test_watchdog_pid_must_be_this_process() -> None:
    """GIVEN WATCHDOG_USEC with WATCHDOG_PID of this process, and of another one
    WHEN read
    THEN this process gets the interval, and for another pid the watchdog is not ours (None)."""
    mine = {"WATCHDOG_USEC": "2000000", "WATCHDOG_PID": str(os.getpid())}
    assert Notifier(mine).watchdog_s == 2.0
    other = {"WATCHDOG_USEC": "2000000", "WATCHDOG_PID": str(os.getpid() + 1)}
    assert Notifier(other).watchdog_s is None


def test_watchdog_usec_that_is_not_a_positive_integer_means_no_watchdog() -> None:
    """GIVEN WATCHDOG_USEC of '0', '-5', 'abc' or '' WHEN read THEN there is no watchdog."""
    for value in ("0", "-5", "abc", ""):
        assert Notifier({"WATCHDOG_USEC": value}).watchdog_s is None, value
