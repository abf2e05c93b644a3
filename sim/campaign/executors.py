"""Where a campaign's missions fly: a local process pool (the default) or the workers of an
existing ``dask.distributed`` cluster. Both run :func:`sim.campaign.mission.fly` on the same
missions with the same settings, so a mission's row does not depend on which one flew it.

Each yields ``(mission, result, files)`` as missions finish: ``files`` is None when the mission
flew straight into ``out`` (the pool), or its directory's files as bytes (a remote worker).
A mission whose task itself fails (a worker lost) still yields, with an ``error`` row.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
import uuid
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from multiprocessing.util import Finalize
from pathlib import Path
from typing import Any, Protocol

from sim.campaign import mission as one
from sim.campaign.plan import Mission, Settings
from sim.campaign.results import mission_dir
from sim.supervisor import GRACE_S, Child, serving_b2

Finished = tuple[Mission, dict[str, Any], dict[str, bytes] | None]

ORPHAN_POLL_S = 0.2
"""How often a pool worker checks that the campaign process is still there."""


class Executor(Protocol):
    """Flies missions; ``cores`` is what missions per core-hour is counted against."""

    cores: int

    def run(
        self, missions: Sequence[Mission], settings: Settings, out: Path
    ) -> Iterator[Finished]: ...


def task_failed(mission: Mission, exc: BaseException) -> dict[str, Any]:
    """The result of a mission whose task never returned (its worker died or was lost)."""
    row: dict[str, Any] = {column: None for column in one.COLUMNS}
    row.update(
        mission=mission.id,
        world=mission.world,
        family=mission.family,
        seed=mission.seed,
        profile=mission.profile,
        wall_s=0.0,
        exit_status="error",
        failure=f"task failed: {type(exc).__name__}: {exc}",
    )
    return {"row": row, "report": None, "timing": {}}


def _watch_parent(parent: int) -> None:
    # A campaign process killed by SIGKILL cannot stop its pool; its workers notice here and
    # go too, and their children (B1, B2) get their parent-death SIGTERM. A worker that kept
    # flying would race the resumed campaign for the same mission directory.
    while os.getppid() == parent:
        time.sleep(ORPHAN_POLL_S)
    os.kill(os.getpid(), signal.SIGKILL)


def _pool_worker_init(parent: int) -> None:
    # Ctrl-C reaches the whole foreground group; the campaign process decides what stops.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


_SERVING_B2: Child | None = None
"""This pool worker's B2, serving its missions one after another (:func:`_serving_b2`)."""

SERVING_LOG_DIR = "b2-serving"
"""Where under a campaign's OUT each pool worker's B2 logs, ``worker-<pid>.log``, whole."""


def _serving_b2(out: Path) -> Child:
    """The worker's B2, made on its first mission: starting B2 (importing numba and loading
    its kernels) took 0.7-1.9 s of a paper-case2 mission's 5 s. Each B1 opens a session of its
    own, so a mission's outcome does not depend on the missions B2 served before it (the
    Dask executor, which starts a B2 per mission, gives the same rows). It logs into the
    campaign's ``out`` (:data:`SERVING_LOG_DIR`), and goes with the worker: stopped at the
    worker's exit, and sent SIGTERM if the worker dies."""
    global _SERVING_B2
    if _SERVING_B2 is None:
        logs = out / SERVING_LOG_DIR
        logs.mkdir(parents=True, exist_ok=True)
        _SERVING_B2 = serving_b2(logs / f"worker-{os.getpid()}.log")
        Finalize(None, _SERVING_B2.stop, args=(GRACE_S,), exitpriority=10)
    return _SERVING_B2


def _pool_task(mission: Mission, settings: Settings, out: Path) -> dict[str, Any]:
    return one.fly(mission, settings, mission_dir(out, mission.id), b2=_serving_b2(out))


class LocalPool:
    """``--jobs`` worker processes on this machine (spawned, so no worker inherits the campaign
    process's threads), each flying one mission at a time into ``out``. ``cores`` is the jobs,
    or the machine's cores where there are fewer: more jobs than cores share them."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self.cores = min(jobs, os.cpu_count() or jobs)

    def run(self, missions: Sequence[Mission], settings: Settings, out: Path) -> Iterator[Finished]:
        if not missions:
            return
        pool = ProcessPoolExecutor(
            max_workers=min(self.jobs, len(missions)),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_pool_worker_init,
            initargs=(os.getpid(),),
        )
        try:
            futures: dict[Future[dict[str, Any]], Mission] = {
                pool.submit(_pool_task, m, settings, out): m for m in missions
            }
            for future in as_completed(futures):
                mission = futures[future]
                try:
                    result = future.result()
                except Exception as exc:  # a lost worker is that mission's row
                    result = task_failed(mission, exc)
                yield mission, result, None
        except BaseException:
            # Interrupted: the workers' missions are abandoned (they would be flown again on
            # resume), so stop them now rather than wait for them.
            for process in list(getattr(pool, "_processes", {}).values()):
                process.kill()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()


class DaskCluster:
    """The workers of an existing ``dask.distributed`` scheduler at ``address``: one task per
    mission (:func:`sim.campaign.mission.fly_remote`), its files gathered back."""

    def __init__(self, address: str, connect_timeout_s: float = 30.0) -> None:
        from distributed import Client

        self._client = Client(address, timeout=connect_timeout_s)
        self.cores = max(1, sum(self._client.nthreads().values()))

    def run(self, missions: Sequence[Mission], settings: Settings, out: Path) -> Iterator[Finished]:
        from distributed import as_completed as dask_completed

        token = uuid.uuid4().hex[:8]
        futures = {
            self._client.submit(
                one.fly_remote, m, settings, key=f"auh-mission-{m.id}-{token}", retries=0
            ): m
            for m in missions
        }
        try:
            for future in dask_completed(list(futures)):
                mission = futures[future]
                try:
                    result, files = future.result()
                except Exception as exc:  # a lost task is that mission's row
                    result, files = task_failed(mission, exc), {}
                yield mission, result, files
        finally:
            self._client.cancel(list(futures))

    def close(self) -> None:
        self._client.close()
