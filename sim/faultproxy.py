"""A fault-injecting proxy for the B1-B2 link: it delays, drops, duplicates and reorders frames.

    python -m sim.faultproxy --listen tcp://127.0.0.1:P1 --upstream tcp://127.0.0.1:P2 \\
        [--drop 0.2] [--delay-ms 100] [--jitter-ms 0] [--duplicate 0.05] [--reorder 0.05] [--seed N]

B1 connects to ``--listen`` as it would to B2; the proxy forwards each frame to B2 at
``--upstream`` (and each reply back) after applying the faults, in both directions, from one
seeded RNG. A reordered frame is held back one extra delay so that the frames behind it overtake
it. It serves one B1 at a time (replies go to the B1 that spoke last) and runs until SIGTERM or
SIGINT. It prints ``READY listen=...`` on stderr once both sockets are up.
"""

from __future__ import annotations

import argparse
import heapq
import random
import signal
import sys
import time
from dataclasses import dataclass
from types import FrameType

import zmq

from protocol.transport import LinkOptions, bound_endpoint, dealer, router


@dataclass(frozen=True)
class LinkFaults:
    drop_prob: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    duplicate_prob: float = 0.0
    reorder_prob: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop_prob", "duplicate_prob", "reorder_prob"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name}: must be in [0, 1], got {value}")
        for name in ("delay_s", "jitter_s"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)}")


@dataclass
class FaultCounts:
    forwarded: int = 0
    dropped: int = 0
    duplicated: int = 0
    reordered: int = 0


def schedule(faults: LinkFaults, rng: random.Random, now_s: float) -> tuple[list[float], bool]:
    """When to release one frame: an empty list drops it, two times duplicate it. Pure: the
    RNG and the time are arguments. Returns (release times, reordered)."""
    if rng.random() < faults.drop_prob:
        return [], False
    delay = faults.delay_s + (rng.uniform(0.0, faults.jitter_s) if faults.jitter_s else 0.0)
    reordered = rng.random() < faults.reorder_prob
    if reordered:
        delay += max(faults.delay_s, 0.02)
    times = [now_s + delay]
    if rng.random() < faults.duplicate_prob:
        times.append(now_s + delay + 0.001)
    return times, reordered


class FaultProxy:
    """The proxy's sockets and its queue of frames waiting for their release time."""

    def __init__(self, listen: str, upstream: str, faults: LinkFaults) -> None:
        self.faults = faults
        self.rng = random.Random(faults.seed)
        self.counts = FaultCounts()
        self.context = zmq.Context()
        # Bigger queues than the boards use: the proxy must not add losses of its own.
        options = LinkOptions(sndhwm=10_000, rcvhwm=10_000)
        self.front = router(self.context, listen, options)
        self.back = dealer(self.context, upstream, options)
        self.listen = bound_endpoint(self.front)
        self._client: bytes | None = None
        self._queue: list[tuple[float, int, str, bytes]] = []
        self._order = 0
        self.stopped = False

    def _enqueue(self, direction: str, frame: bytes, now_s: float) -> None:
        times, reordered = schedule(self.faults, self.rng, now_s)
        if not times:
            self.counts.dropped += 1
            return
        self.counts.reordered += reordered
        self.counts.duplicated += len(times) - 1
        for release in times:
            self._order += 1
            heapq.heappush(self._queue, (release, self._order, direction, frame))

    def _release(self, now_s: float) -> None:
        while self._queue and self._queue[0][0] <= now_s:
            _, _, direction, frame = heapq.heappop(self._queue)
            try:
                if direction == "up":
                    self.back.send(frame, zmq.NOBLOCK)
                elif self._client is not None:
                    self.front.send_multipart([self._client, frame], zmq.NOBLOCK)
            except zmq.Again:
                self.counts.dropped += 1
                continue
            self.counts.forwarded += 1

    def run(self) -> None:
        poller = zmq.Poller()
        poller.register(self.front, zmq.POLLIN)
        poller.register(self.back, zmq.POLLIN)
        while not self.stopped:
            now = time.monotonic()
            wait_ms = 100 if not self._queue else max(0, int((self._queue[0][0] - now) * 1000))
            events = dict(poller.poll(min(wait_ms, 100)))
            now = time.monotonic()
            if self.front in events:
                while True:
                    try:
                        client, frame = self.front.recv_multipart(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    except ValueError:  # not [id, frame]: not ours to forward
                        continue
                    self._client = client
                    self._enqueue("up", frame, now)
            if self.back in events:
                while True:
                    try:
                        frame = self.back.recv(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    self._enqueue("down", frame, now)
            self._release(time.monotonic())

    def close(self) -> None:
        self.front.close(0)
        self.back.close(0)
        self.context.term()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim.faultproxy", description=__doc__)
    parser.add_argument("--listen", required=True)
    parser.add_argument("--upstream", required=True)
    parser.add_argument("--drop", type=float, default=0.0)
    parser.add_argument("--delay-ms", type=float, default=0.0)
    parser.add_argument("--jitter-ms", type=float, default=0.0)
    parser.add_argument("--duplicate", type=float, default=0.0)
    parser.add_argument("--reorder", type=float, default=0.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        faults = LinkFaults(
            args.drop,
            args.delay_ms / 1e3,
            args.jitter_ms / 1e3,
            args.duplicate,
            args.reorder,
            args.seed,
        )
    except ValueError as exc:
        print(f"faultproxy: {exc}", file=sys.stderr)
        return 2
    proxy = FaultProxy(args.listen, args.upstream, faults)

    def stop(signum: int, frame: FrameType | None) -> None:
        proxy.stopped = True

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    print(f"faultproxy READY listen={proxy.listen}", file=sys.stderr, flush=True)
    try:
        proxy.run()
    finally:
        counts = proxy.counts
        print(
            f"faultproxy done forwarded={counts.forwarded} dropped={counts.dropped} "
            f"duplicated={counts.duplicated} reordered={counts.reordered}",
            file=sys.stderr,
            flush=True,
        )
        proxy.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
