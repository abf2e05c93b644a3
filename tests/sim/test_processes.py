"""sim.processes: children logged to files, waited for, stopped, described and reaped, and the
notify socket stand-in, with small stand-in child programs (each test well under a second)."""

from __future__ import annotations

import math
import os
import signal
import socket
import sys
import time
from pathlib import Path

import psutil
import pytest

from sim import processes

CHATTY = r"""
import sys
line = "x" * 1023 + "\n"
for _ in range(2048):
    sys.stdout.write(line)
    sys.stderr.write(line)
sys.stdout.flush()
print("READY after 4 MiB", file=sys.stderr, flush=True)
import time; time.sleep(600)
"""

STUBBORN = r"""
import signal, sys, time
signal.signal(signal.SIGTERM, signal.SIG_IGN)
print("READY ignoring SIGTERM", file=sys.stderr, flush=True)
while True:
    time.sleep(1)
"""

POLITE = r"""
import signal, sys, time
def on_term(signum, frame):
    print("closing on SIGTERM", file=sys.stderr, flush=True)
    sys.exit(0)
signal.signal(signal.SIGTERM, on_term)
print("READY", file=sys.stderr, flush=True)
while True:
    time.sleep(1)
"""


def python(code: str, *args: str) -> list[str]:
    return [sys.executable, "-c", code, *args]


def gone(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def test_a_child_writing_megabytes_never_blocks_and_all_of_it_is_in_the_log(
    tmp_path: Path,
) -> None:
    """GIVEN a child that writes 4 MiB to stdout and stderr (64 times a pipe's buffer) before
    READY, with nobody reading
    WHEN waited for
    THEN READY comes, and the log holds every byte of both streams."""
    log = tmp_path / "chatty.log"
    child = processes.spawn(python(CHATTY), log)
    try:
        match = processes.wait_for(child, log, r"READY after (\d+) MiB", timeout_s=60.0)
        assert match.group(1) == "4"
        assert match.string == "READY after 4 MiB"
    finally:
        usage = processes.stop(child, grace_s=5.0)
    assert usage.returncode == -signal.SIGTERM
    assert log.read_text().count("x" * 1023 + "\n") == 2 * 2048


def test_a_line_is_matched_only_once_it_is_complete(tmp_path: Path) -> None:
    """GIVEN a child that writes half a READY line, pauses, then finishes it
    WHEN the log is followed THEN the line comes whole, with its port, and only once."""
    code = (
        "import sys, time\n"
        "sys.stderr.write('auh-b2 INFO REA'); sys.stderr.flush(); time.sleep(0.3)\n"
        "sys.stderr.write('DY bind=tcp://127.0.0.1:5555\\nnext\\n'); sys.stderr.flush()\n"
    )
    log = tmp_path / "b2.log"
    child = processes.spawn(python(code), log)
    follower = processes.LogFollower(log)
    try:
        time.sleep(0.15)
        assert follower.read() == []
        match = processes.wait_for(child, log, r"READY bind=tcp://[\d.]+:(\d+)$", timeout_s=30.0)
        assert match.group(1) == "5555"
    finally:
        processes.stop(child)
    assert follower.read(final=True) == ["auh-b2 INFO READY bind=tcp://127.0.0.1:5555", "next"]
    assert follower.read(final=True) == []


def test_a_follower_starts_at_its_offset_and_keeps_an_unended_last_line_for_the_end(
    tmp_path: Path,
) -> None:
    """GIVEN a log with an earlier life's lines and a new one being written
    WHEN followed from where the new life starts THEN only the new lines come; a last line
    without its end comes only when the writer is known to have exited."""
    log = tmp_path / "b2.log"
    log.write_bytes(b"old READY\n")
    follower = processes.LogFollower(log, offset=log.stat().st_size)
    with open(log, "ab") as handle:
        handle.write(b"new READY\r\nhalf")
    assert follower.read() == ["new READY"]
    assert follower.read() == []
    assert follower.read(final=True) == ["half"]
    assert processes.LogFollower(tmp_path / "missing.log").read(final=True) == []


def test_a_child_that_exits_before_its_line_is_reported_with_its_log(tmp_path: Path) -> None:
    """GIVEN a child that prints an error and exits 3 WHEN waited for THEN ChildError names it
    and ends with its last log line, and reaping gives 3."""
    log = tmp_path / "child.log"
    child = processes.spawn(python("import sys; print('bad key', file=sys.stderr); exit(3)"), log)
    with pytest.raises(
        processes.ChildError, match=r"^-c import sys.* exited before READY:\nbad key$"
    ):
        processes.wait_for(child, log, "READY", timeout_s=30.0)
    assert processes.reap(child).returncode == 3


def test_no_line_within_the_timeout_is_an_error_naming_what_was_waited_for(
    tmp_path: Path,
) -> None:
    """GIVEN a child that never says READY WHEN waited for 0.3 s THEN ChildError says so."""
    log = tmp_path / "child.log"
    child = processes.spawn(python("import time; print('warming up'); time.sleep(600)"), log)
    try:
        # The child's line first, so that the 0.3 s below is all waiting for READY: on a loaded
        # host the interpreter alone can take longer than that to start.
        deadline = time.monotonic() + 60.0
        while "warming up" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.05)
        with pytest.raises(
            processes.ChildError, match=r"^no READY bind within 0.3 s:\nwarming up$"
        ):
            processes.wait_for(child, log, r"READY bind=(\S+)", timeout_s=0.3, what="READY bind")
    finally:
        processes.stop(child)


def test_stop_is_sigterm_first(tmp_path: Path) -> None:
    """GIVEN a child that closes on SIGTERM WHEN stopped THEN it exits 0 by itself, having
    logged why, well inside the grace period."""
    log = tmp_path / "child.log"
    child = processes.spawn(python(POLITE), log)
    processes.wait_for(child, log, "READY", timeout_s=30.0)
    started = time.monotonic()
    usage = processes.stop(child, grace_s=10.0)
    assert usage.returncode == 0
    assert time.monotonic() - started < 5.0
    assert log.read_text().splitlines()[-1] == "closing on SIGTERM"


def test_stop_escalates_to_sigkill_after_the_grace(tmp_path: Path) -> None:
    """GIVEN a child that ignores SIGTERM WHEN stopped with a 0.3 s grace THEN it is SIGKILLed
    after the grace, not before."""
    log = tmp_path / "child.log"
    child = processes.spawn(python(STUBBORN), log)
    processes.wait_for(child, log, "READY", timeout_s=30.0)
    started = time.monotonic()
    usage = processes.stop(child, grace_s=0.3)
    assert usage.returncode == -signal.SIGKILL
    assert time.monotonic() - started >= 0.3
    assert gone(child.pid)


def test_a_paused_child_is_continued_so_it_can_act_on_sigterm(tmp_path: Path) -> None:
    """GIVEN a child paused by SIGSTOP WHEN stopped THEN it gets SIGCONT too and exits 0."""
    log = tmp_path / "child.log"
    child = processes.spawn(python(POLITE), log)
    processes.wait_for(child, log, "READY", timeout_s=30.0)
    os.kill(child.pid, signal.SIGSTOP)
    assert processes.stop(child, grace_s=10.0).returncode == 0


def test_a_group_stop_takes_what_the_child_started(tmp_path: Path) -> None:
    """GIVEN a child in its own session that started a grandchild ignoring SIGTERM
    WHEN the group is stopped THEN the child exits by SIGTERM and the grandchild is gone too."""
    code = (
        "import subprocess, sys, time\n"
        "g = subprocess.Popen([sys.executable, '-c', "
        "'import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(600)'])\n"
        "print(f'READY grandchild={g.pid}', flush=True)\n"
        "time.sleep(600)\n"
    )
    log = tmp_path / "child.log"
    child = processes.spawn(python(code), log, own_session=True)
    grandchild = int(processes.wait_for(child, log, r"grandchild=(\d+)", timeout_s=30.0).group(1))
    usage = processes.stop(child, grace_s=5.0, group=True)
    assert usage.returncode == -signal.SIGTERM
    for _ in range(100):
        if gone(grandchild):
            break
        time.sleep(0.02)
    assert gone(grandchild)


def test_a_child_dies_with_its_parent(tmp_path: Path) -> None:
    """GIVEN a parent that started a child with die_with_parent WHEN the parent is SIGKILLed (no
    finally of its can run) THEN the kernel SIGTERMs the child."""
    code = (
        "import sys, time\n"
        "from pathlib import Path\n"
        "from sim import processes\n"
        "child = processes.spawn([sys.executable, '-c', 'import time; time.sleep(600)'],\n"
        "    Path(sys.argv[1]), die_with_parent=True)\n"
        "print(f'READY child={child.pid}', flush=True)\n"
        "time.sleep(600)\n"
    )
    log = tmp_path / "parent.log"
    parent = processes.spawn(python(code, str(tmp_path / "child.log")), log)
    child = int(processes.wait_for(parent, log, r"child=(\d+)", timeout_s=30.0).group(1))
    os.kill(parent.pid, signal.SIGKILL)
    assert processes.reap(parent).returncode == -signal.SIGKILL
    for _ in range(250):
        if gone(child):
            break
        time.sleep(0.02)
    assert gone(child)


def test_reaping_reports_the_footprint(tmp_path: Path) -> None:
    """GIVEN a child that holds 32 MiB and exits WHEN reaped THEN its peak RSS is at least that;
    GIVEN one Popen reaped already THEN its exit code stands and the usage is NaN."""
    code = "block = bytearray(32 * 1024 * 1024); import time; time.sleep(0.05)"
    child = processes.spawn(python(code), tmp_path / "child.log")
    usage = processes.reap(child, timeout_s=30.0)
    assert usage.returncode == 0 and usage.peak_rss_mb >= 32.0 and usage.cpu_s >= 0.0
    other = processes.spawn(python("exit(5)"), tmp_path / "other.log")
    other.wait()
    again = processes.reap(other)
    assert again.returncode == 5 and math.isnan(again.peak_rss_mb)


@pytest.mark.parametrize(
    ("returncode", "described"),
    [
        (0, "exited with 0"),
        (3, "exited with 3"),
        (-signal.SIGKILL, "killed by SIGKILL"),
        (-signal.SIGTERM, "killed by SIGTERM"),
        (-200, "killed by signal 200"),
        (None, "still running"),
    ],
)
def test_an_exit_is_described_as_a_person_would(returncode: int | None, described: str) -> None:
    assert processes.describe_exit(returncode) == described


def test_a_logged_process_leaves_nothing_behind(tmp_path: Path) -> None:
    """GIVEN a LoggedProcess used as a context manager WHEN the block ends THEN it is stopped,
    its exit status kept, and its log readable."""
    with processes.LoggedProcess(python(POLITE), tmp_path / "child.log") as child:
        assert child.wait_for("^READY$", 30.0).string == "READY"
        assert child.running()
    assert child.proc.returncode == 0
    assert child.lines() == ["READY", "closing on SIGTERM"]


def test_the_notify_listener_hands_out_datagrams_in_order(tmp_path: Path) -> None:
    """GIVEN a listener on a path and one on an abstract address WHEN datagrams are sent to
    each THEN recv hands them out in order, drain takes what is left, recv then times out,
    ``received`` keeps everything, and closing removes the path."""
    path = tmp_path / "notify.sock"
    for listener in (processes.NotifyListener(str(path)), processes.NotifyListener()):
        try:
            target = listener.address
            bind_to = "\0" + target[1:] if target.startswith("@") else target
            with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as sender:
                for message in ("READY=1", "WATCHDOG=1", "WATCHDOG=1", "STOPPING=1"):
                    sender.sendto(message.encode(), bind_to)
            assert listener.recv(5.0) == "READY=1"
            assert listener.wait_for(4) == ["READY=1", "WATCHDOG=1", "WATCHDOG=1", "STOPPING=1"]
            assert listener.drain() == ["WATCHDOG=1", "WATCHDOG=1", "STOPPING=1"]
            assert listener.recv(0.05) is None
        finally:
            listener.close()
    assert not path.exists()


def test_a_child_of_spawn_gets_no_terminal_input(tmp_path: Path) -> None:
    """GIVEN a child reading its stdin WHEN spawned THEN it reads end of file at once (stdin is
    /dev/null, so it can never wait on the terminal)."""
    code = "import sys; print(repr(sys.stdin.read()))"
    child = processes.spawn(python(code), tmp_path / "child.log", stdout=processes.LOG)
    assert processes.reap(child, timeout_s=30.0).returncode == 0
    assert (tmp_path / "child.log").read_text() == "''\n"
