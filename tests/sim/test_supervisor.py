"""sim.supervisor: the SIL supervisor's process handling, with small stand-in child programs.

The stand-ins speak the children's contract (a READY line, B1's progress lines, exit codes,
SIGTERM handling) and nothing else, so every way a run can end (done, a crash of either child,
the timeout, Ctrl-C, a child that ignores SIGTERM or is paused) is checked in well under a second
each. The same paths with the real processes are in tests/scenarios/test_supervision.py.
"""

from __future__ import annotations

import io
import os
import re
import signal
import sys
from pathlib import Path

import psutil
import pytest

from sim.display import Display, Progress
from sim.supervisor import EXIT_TIMEOUT, ChildFailed, RunTimeout, Supervisor, serving_b2

B2_STANDIN = r"""
import os, signal, socket, subprocess, sys, time
mode, marker = sys.argv[1], sys.argv[2]
def on_term(signum, frame):
    print("b2 stand-in: SIGTERM, closing", flush=True)
    sys.exit(0)
signal.signal(signal.SIGTERM, on_term)
if mode == "crash-before-ready":
    print("b2 stand-in: fatal: cannot bind", flush=True)
    sys.exit(4)
if mode == "never-ready":
    time.sleep(600)
if mode == "grandchild":
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)  # stand-in"])
    print(f"b2 stand-in: grandchild pid={child.pid}", flush=True)
if mode == "chatty":
    for i in range(40000):
        print(f"auh-b2 DEBUG chatter {i:05d} " + "x" * 80)
host, port = sys.argv[3].removeprefix("tcp://").rsplit(":", 1)
listener = socket.socket()
listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
listener.bind((host, int(port)))
listener.listen()
print(f"auh-b2 INFO READY bind=tcp://{host}:{listener.getsockname()[1]}", flush=True)
if mode == "crash-once" and not os.path.exists(marker):
    open(marker, "w").close()
    time.sleep(0.2)
    os.kill(os.getpid(), signal.SIGKILL)
if mode == "crash-always":
    time.sleep(0.2)
    os.kill(os.getpid(), signal.SIGKILL)
while True:
    time.sleep(1)
"""

B1_STANDIN = r"""
import signal, sys, time
mode = sys.argv[1]
if mode == "stubborn":
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
print(f"auh-b1 INFO READY mission=stand-in waypoints=3 connect={sys.argv[3]}", flush=True)
for i in range(1, 4):
    print(f"auh-b1 INFO progress waypoint={i}/3 mode=cruise t_s={10 * i}.0", flush=True)
    time.sleep(0.05)
if mode == "crash":
    print("auh-b1 ERROR unexpected fault: something broke", flush=True)
    sys.exit(3)
if mode == "slow":
    time.sleep(1.5)
if mode in ("forever", "stubborn"):
    while True:
        time.sleep(1)
print("auh-b1 INFO done completed=true", flush=True)
"""


def standin(script: str, mode: str, marker: Path | None, endpoint: str) -> list[str]:
    return [sys.executable, "-c", script, mode, str(marker or ""), endpoint]


def supervisor(
    tmp_path: Path, b2_mode: str, b1_mode: str, **options: object
) -> tuple[Supervisor, io.StringIO]:
    out = io.StringIO()
    sup = Supervisor(
        lambda bind: standin(B2_STANDIN, b2_mode, tmp_path / "crashed-once", bind),
        lambda endpoint: standin(B1_STANDIN, b1_mode, None, endpoint),
        tmp_path,
        Display(out, tty=False),
        **options,  # type: ignore[arg-type]
    )
    return sup, out


def assert_gone(pids: list[int]) -> None:
    """None of ``pids`` runs a stand-in any more (a reused pid would run something else)."""
    assert pids, "no pid recorded"
    for pid in pids:
        try:
            cmdline = psutil.Process(pid).cmdline()
        except (psutil.NoSuchProcess, psutil.ZombieProcess):
            continue
        assert not any("stand-in" in part for part in cmdline), f"pid {pid} still runs"


def test_a_finished_b1_stops_b2_with_sigterm(tmp_path: Path) -> None:
    """GIVEN B2 ready and B1 that flies 3 waypoints and exits 0
    WHEN supervised
    THEN the outcome has B1's exit 0 and its last progress, B2 got SIGTERM (it says so in its
    log), both logs are written and neither process is left."""
    sup, _ = supervisor(tmp_path, "ok", "ok")
    outcome = sup.run()
    assert outcome.b1_returncode == 0
    assert outcome.b2_restarts == 0
    assert outcome.last_progress == Progress(3, 3, "cruise", 30.0)
    assert "b2 stand-in: SIGTERM, closing" in (tmp_path / "b2.log").read_text()
    assert sup.b2.proc is not None and sup.b2.proc.returncode == 0
    assert "auh-b1 INFO done completed=true" in (tmp_path / "b1.log").read_text()
    assert_gone(outcome.b1_pids + outcome.b2_pids)


def test_a_chatty_b2_neither_stalls_nor_loses_a_line(tmp_path: Path) -> None:
    """GIVEN B2 that logs 3.6 MB before READY, far more than a pipe holds
    WHEN supervised THEN READY is seen, B1 flies its 3 waypoints, and b2.log holds every line."""
    sup, _ = supervisor(tmp_path, "chatty", "ok")
    outcome = sup.run()
    assert outcome.b1_returncode == 0
    lines = (tmp_path / "b2.log").read_text().splitlines()
    chatter = [line for line in lines if " chatter " in line]
    assert len(chatter) == 40000 and chatter[-1].startswith("auh-b2 DEBUG chatter 39999 ")
    assert_gone(outcome.b1_pids + outcome.b2_pids)


def test_a_crashed_b1_gives_its_exit_code_and_last_lines(tmp_path: Path) -> None:
    """GIVEN B1 that fails with exit 3 WHEN supervised THEN the outcome carries 3 and B1's last
    line, and B2 is stopped."""
    sup, _ = supervisor(tmp_path, "ok", "crash")
    outcome = sup.run()
    assert outcome.b1_returncode == 3
    assert outcome.b1_tail[-1] == "auh-b1 ERROR unexpected fault: something broke"
    assert_gone(outcome.b1_pids + outcome.b2_pids)


def test_b2_dying_while_b1_runs_is_restarted_and_counted(tmp_path: Path) -> None:
    """GIVEN B2 that is killed once after READY while B1 still runs
    WHEN supervised
    THEN B2 is started again on the port its first READY named, the restart is counted, B1
    finishes, and both B2 processes are gone."""
    sup, out = supervisor(tmp_path, "crash-once", "slow")
    outcome = sup.run()
    assert outcome.b1_returncode == 0
    assert outcome.b2_restarts == 1
    assert len(outcome.b2_pids) == 2 and outcome.b2_pids[0] != outcome.b2_pids[1]
    ready = re.findall(r"READY bind=(\S+)", (tmp_path / "b2.log").read_text())
    assert len(ready) == 2 and ready[0] == ready[1] == sup.endpoint
    assert sup.b2.argv[-1] == sup.endpoint
    assert (
        "auh-sil b2 killed by SIGKILL while b1 runs: restart 1 on the same port" in out.getvalue()
    )
    assert_gone(outcome.b1_pids + outcome.b2_pids)


def test_b2_dying_more_often_than_allowed_fails_the_run(tmp_path: Path) -> None:
    """GIVEN B2 that dies after every start and one restart allowed
    WHEN supervised
    THEN the run fails naming B2 and the restarts, and nothing is left."""
    sup, _ = supervisor(tmp_path, "crash-always", "forever", max_b2_restarts=1)
    with pytest.raises(ChildFailed, match=r"^b2: killed by SIGKILL after 1 restarts; giving up$"):
        sup.run()
    assert sup.b2_restarts == 1
    assert_gone(sup.b1.pids + sup.b2.pids)


def test_the_timeout_stops_both(tmp_path: Path) -> None:
    """GIVEN B1 that never ends WHEN the run's timeout passes THEN RunTimeout, nothing left."""
    sup, _ = supervisor(tmp_path, "ok", "forever", timeout_s=1.0)
    with pytest.raises(RunTimeout, match=r"longer than 1 s"):
        sup.run()
    assert RunTimeout.exit_code == EXIT_TIMEOUT
    assert_gone(sup.b1.pids + sup.b2.pids)


def test_a_child_that_ignores_sigterm_is_killed_after_the_grace(tmp_path: Path) -> None:
    """GIVEN B1 that ignores SIGTERM WHEN the timeout stops the run THEN B1 is SIGKILLed after
    the grace period and nothing is left."""
    sup, _ = supervisor(tmp_path, "ok", "stubborn", timeout_s=1.0, grace_s=0.5)
    with pytest.raises(RunTimeout):
        sup.run()
    assert sup.b1.proc is not None and sup.b1.proc.returncode == -signal.SIGKILL
    assert_gone(sup.b1.pids + sup.b2.pids)


@pytest.mark.usefixtures("terminal_sigint")
def test_ctrl_c_stops_both(tmp_path: Path) -> None:
    """GIVEN a run in progress WHEN SIGINT reaches the orchestrator (Ctrl-C) THEN
    KeyboardInterrupt comes out only after both children are stopped."""

    def press_ctrl_c(_sup: Supervisor, name: str, line: str) -> None:
        if name == "b1" and "waypoint=2/3" in line:
            os.kill(os.getpid(), signal.SIGINT)

    # The run timeout makes a lost interrupt fail in seconds.
    sup, _ = supervisor(tmp_path, "ok", "forever", on_line=press_ctrl_c, timeout_s=60.0)
    with pytest.raises(KeyboardInterrupt):
        sup.run()
    assert not sup.b1.running() and not sup.b2.running()
    assert "b2 stand-in: SIGTERM, closing" in (tmp_path / "b2.log").read_text()
    assert_gone(sup.b1.pids + sup.b2.pids)


def test_a_paused_b2_is_still_stopped_at_the_end(tmp_path: Path) -> None:
    """GIVEN B2 paused with SIGSTOP during the run WHEN B1 ends THEN B2 is continued, acts on
    its SIGTERM and exits 0."""

    def pause_b2(sup: Supervisor, name: str, line: str) -> None:
        if name == "b1" and "waypoint=1/3" in line and sup.b2.pid is not None:
            os.kill(sup.b2.pid, signal.SIGSTOP)

    sup, _ = supervisor(tmp_path, "ok", "ok", on_line=pause_b2)
    outcome = sup.run()
    assert outcome.b1_returncode == 0
    assert sup.b2.proc is not None and sup.b2.proc.returncode == 0
    assert "b2 stand-in: SIGTERM, closing" in (tmp_path / "b2.log").read_text()
    assert_gone(outcome.b2_pids)


def test_a_grandchild_goes_with_its_process_group(tmp_path: Path) -> None:
    """GIVEN B2 that started a process of its own WHEN the run ends THEN that process is gone
    too (the whole group is signalled)."""
    sup, _ = supervisor(tmp_path, "grandchild", "ok")
    outcome = sup.run()
    found = re.search(r"grandchild pid=(\d+)", (tmp_path / "b2.log").read_text())
    assert found is not None
    grandchild = int(found.group(1))
    assert_gone([grandchild, *outcome.b2_pids])


def test_b2_that_never_says_ready_fails_the_start(tmp_path: Path) -> None:
    """GIVEN B2 that never logs READY WHEN the start timeout passes THEN the run fails naming
    it, B1 is never started and B2 is stopped."""
    sup, _ = supervisor(tmp_path, "never-ready", "ok", start_timeout_s=1.0)
    with pytest.raises(ChildFailed, match=r"^b2: no READY within 1 s$"):
        sup.run()
    assert sup.b1.pids == []
    assert_gone(sup.b2.pids)


def test_b2_that_exits_before_ready_fails_with_its_last_lines(tmp_path: Path) -> None:
    """GIVEN B2 that exits 4 at start WHEN supervised THEN ChildFailed carries its last line."""
    sup, _ = supervisor(tmp_path, "crash-before-ready", "ok")
    with pytest.raises(ChildFailed, match=r"^b2: exited with 4 before READY$") as caught:
        sup.run()
    assert caught.value.tail == ["b2 stand-in: fatal: cannot bind"]
    assert sup.b1.pids == []


def test_b1_connects_to_the_port_b2_bound(tmp_path: Path) -> None:
    """GIVEN B2 told to bind port 0 WHEN supervised THEN B2's READY names the port the kernel
    gave it, the supervisor says it, and B1 is started with that endpoint, not port 0."""
    sup, out = supervisor(tmp_path, "ok", "ok")
    outcome = sup.run()
    assert outcome.b1_returncode == 0
    (bound,) = re.findall(r"READY bind=(\S+)", (tmp_path / "b2.log").read_text())
    assert bound.startswith("tcp://127.0.0.1:") and not bound.endswith(":0")
    assert sup.endpoint == bound
    assert (
        f"auh-b1 INFO READY mission=stand-in waypoints=3 connect={bound}"
        in (tmp_path / "b1.log").read_text()
    )
    assert f"auh-sil b2 on {bound}, ready after " in out.getvalue()


def _serving_run(tmp_path: Path, name: str, serving, b1_mode: str = "ok", **options: object):
    out, seen = io.StringIO(), []
    run_dir = tmp_path / name
    run_dir.mkdir()
    sup = Supervisor(
        lambda bind: standin(B2_STANDIN, "ok", None, bind),
        lambda endpoint: standin(B1_STANDIN, b1_mode, None, endpoint),
        run_dir,
        Display(out, tty=False),
        b2=serving,
        on_line=lambda _sup, child, line: seen.append((child, line)),
        **options,  # type: ignore[arg-type]
    )
    return sup, sup.run(), seen, run_dir


def test_a_serving_b2_serves_the_next_run_without_a_restart(tmp_path: Path) -> None:
    """GIVEN a serving B2 started by a first run
    WHEN a second run is supervised with it
    THEN B2 is the same process, still running after both runs, B1 of the second run connects
    to the endpoint B2's one READY named, the second run's hook is handed that READY line, each
    run's b2.log holds only its own lines, and the second run owns no B2 process. Killed
    between runs, the next run starts it again and it says READY again."""
    serving = serving_b2(tmp_path / "serving.log")
    _, outcome1, _, dir1 = _serving_run(tmp_path, "run1", serving)
    assert outcome1.b1_returncode == 0 and serving.running()
    pid = serving.pid
    second, outcome2, seen, dir2 = _serving_run(tmp_path, "run2", serving)
    assert outcome2.b1_returncode == 0 and serving.running() and serving.pid == pid
    assert outcome2.b2_restarts == 0 and serving.generation == 1
    (bound,) = re.findall(r"READY bind=(\S+)", (dir1 / "b2.log").read_text())
    assert second.endpoint == bound
    assert f"connect={bound}" in (dir2 / "b1.log").read_text()
    assert ("b2", serving.ready_line) in seen and bound in str(serving.ready_line)
    assert (dir2 / "b2.log").read_text() == ""
    assert pid not in second.owned_pids() and second.owned_pids() == outcome2.b1_pids
    serving.stop(1.0)
    _, outcome3, _, dir3 = _serving_run(tmp_path, "run3", serving)
    assert outcome3.b1_returncode == 0 and serving.generation == 2 and serving.pid != pid
    assert "READY bind=" in (dir3 / "b2.log").read_text()
    serving.stop(1.0)
    assert_gone(outcome1.b1_pids + outcome2.b1_pids + outcome3.b1_pids + serving.pids)


def test_a_run_that_times_out_stops_its_serving_b2(tmp_path: Path) -> None:
    """GIVEN a serving B2 and a B1 that never ends WHEN the run times out THEN B2 is stopped
    with B1: a wedged B2 must not fail every run after it."""
    serving = serving_b2(tmp_path / "serving.log")
    with pytest.raises(RunTimeout):
        _serving_run(tmp_path, "run1", serving, b1_mode="forever", timeout_s=1.0)
    assert not serving.running()
    assert_gone(serving.pids)
