"""The campaign: one DEALER sends the seeded shots to a live B2 and checks every reply, in order,
against the oracle, in bursts with pauses as long."""

from __future__ import annotations

import os
import random
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import zmq

from bench.fuzz.mutator import Shot, fuzz_seeds, shots
from bench.fuzz.oracle import (
    REPLY_TIMEOUT_S,
    Expect,
    check_reply,
    error_code,
    error_text,
    expect,
    opens_session,
)
from protocol import Heartbeat, encode
from protocol.transport import dealer

WINDOW = 32
"""Most replies the fuzzer leaves unread: under the link's SNDHWM of 100, so B2 never has to
drop one of our replies for a full queue."""


@dataclass
class CampaignResult:
    """What the fuzzer saw: frames sent by kind, replies checked, and every mismatch (first 20)."""

    frames: int = 0
    by_kind: dict[str, int] = field(default_factory=dict)
    replies: int = 0
    errors: int = 0
    expected_silent: int = 0
    mismatches: list[str] = field(default_factory=list)
    mismatch_count: int = 0
    internal: int = 0
    internal_frames: list[str] = field(default_factory=list)
    lost: int = 0
    seconds: float = 0.0
    """Wall time of the campaign, pauses excluded."""
    windows_ns: list[tuple[int, int]] = field(default_factory=list)


class Fuzzer:
    """One DEALER that sends shots and checks each reply, in order, against :func:`expect`."""

    def __init__(self, context: zmq.Context, endpoint: str) -> None:
        self._sock = dealer(context, endpoint, identity=b"fuzzer-" + os.urandom(4).hex().encode())
        self._pending: list[tuple[int, Expect]] = []
        self.has_session = False
        self.result = CampaignResult()

    def _take_reply(self, timeout_s: float) -> bool:
        if not self._sock.poll(int(timeout_s * 1000), zmq.POLLIN):
            return False
        frame = self._sock.recv()
        self.result.replies += 1
        while True:
            index, wanted = self._pending.pop(0)
            problem = check_reply(wanted, frame)
            # An optional reply that did not come: this frame answers the next expectation.
            if problem is None or not wanted.optional:
                break
        if problem is not None:
            self.result.mismatch_count += 1
            if len(self.result.mismatches) < 20:
                self.result.mismatches.append(f"frame {index}: {problem}")
        code = error_code(frame)
        if code is not None:
            self.result.errors += 1
        if code == "internal":
            self.result.internal += 1
            if len(self.result.internal_frames) < 20:
                self.result.internal_frames.append(f"frame {index}: {error_text(frame)}")
        if "WELCOME" in wanted.types and opens_session(frame):
            self.has_session = True
        return True

    def send(self, shot: Shot) -> None:
        """Send one shot, first reading replies until fewer than WINDOW are outstanding. Every
        expectation is taken before the send, from the session state all earlier replies set."""
        while len(self._pending) >= WINDOW:
            self._settle_one()
        # A HELLO's answer decides has_session for what follows, so nothing is sent behind an
        # unanswered HELLO.
        while self._pending and "WELCOME" in self._pending[-1][1].types:
            self._settle_one()
        wanted = expect(shot.parts, self.has_session)
        index = self.result.frames
        self._sock.send_multipart(list(shot.parts))
        self.result.frames += 1
        self.result.by_kind[shot.kind] = self.result.by_kind.get(shot.kind, 0) + 1
        if wanted.types:
            self._pending.append((index, wanted))
        else:
            self.result.expected_silent += 1
        if wanted.optional:
            self.result.expected_silent += 1
            self._sock.send(encode(Heartbeat(0, 0)))
            self._pending.append((index, Expect(("HEARTBEAT",))))

    def _settle_one(self) -> None:
        if not self._take_reply(REPLY_TIMEOUT_S):
            self.result.lost += len(self._pending)
            raise TimeoutError(
                f"no reply within {REPLY_TIMEOUT_S:g} s to frame {self._pending[0][0]}"
            )

    def drain(self) -> None:
        """Read every outstanding reply."""
        while self._pending:
            self._settle_one()

    def close(self) -> None:
        self._sock.close(0)


def run_campaign(
    endpoint: str,
    frames: int,
    seed: int,
    alive: Callable[[int], bool],
    rate_hz: float = 0.0,
    burst_s: float = 0.0,
) -> CampaignResult:
    """Send ``frames`` fuzz messages seeded with ``seed`` and check every reply; stops early if
    ``alive(frames_sent)`` turns False (asked every 1000 frames) or a reply never comes.
    ``rate_hz`` > 0 paces the sends at that many frames per second; 0 sends as fast as the
    window allows.
    ``burst_s`` > 0: send for that long, read every reply, pause as long, and so on; the
    windows (``time.monotonic_ns``, from the first send to the last reply) go into the result."""
    rng = random.Random(seed)
    seeds = fuzz_seeds()
    context = zmq.Context()
    fuzzer = Fuzzer(context, endpoint)
    start = time.perf_counter()
    window_start_ns = time.monotonic_ns()
    paused_s = 0.0
    try:
        for count, shot in enumerate(shots(rng, seeds)):
            if count >= frames:
                break
            if count % 1000 == 0 and not alive(count):
                break
            if rate_hz > 0.0:
                ahead_s = start + paused_s + count / rate_hz - time.perf_counter()
                if ahead_s > 0.0:
                    time.sleep(ahead_s)
            if burst_s > 0.0 and time.monotonic_ns() - window_start_ns >= burst_s * 1e9:
                fuzzer.drain()
                fuzzer.result.windows_ns.append((window_start_ns, time.monotonic_ns()))
                time.sleep(burst_s)
                paused_s += burst_s
                window_start_ns = time.monotonic_ns()
            fuzzer.send(shot)
        fuzzer.drain()
        fuzzer.result.windows_ns.append((window_start_ns, time.monotonic_ns()))
    except TimeoutError as exc:
        fuzzer.result.mismatches.append(str(exc))
    finally:
        fuzzer.result.seconds = time.perf_counter() - start - paused_s
        fuzzer.close()
        context.term()
    return fuzzer.result
