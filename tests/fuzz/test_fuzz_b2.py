"""Bad input to a live ``auh-b2``: seeded fuzz frames checked reply by reply, malicious sizes
refused cheaply with B2's memory measured, and a good client served alongside.

The long campaign (>= 100k frames) runs by command: ``auh-bench fuzz --frames 100000``.
"""

from __future__ import annotations

import functools
import itertools
import random
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avoider_b2.config import B2Config
from avoider_b2.service import B2Service
from bench import procs
from bench.b2proc import start_loopback_b2
from bench.fuzz import good, malicious, mutator, oracle, runner
from bench.fuzz import report as fuzz_report
from bench.memory import memory_kib
from protocol import MAX_FRAME_BYTES, decode

pytestmark = pytest.mark.fuzz

SEED = 20240611


def draw(count: int, seed: int) -> list[mutator.Shot]:
    """The first ``count`` shots of the generator seeded with ``seed``."""
    return list(itertools.islice(mutator.shots(random.Random(seed), mutator.seed_maps()), count))


@pytest.fixture(scope="module")
def b2(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[int, str]]:
    """One real auh-b2 on a free loopback port: (pid, endpoint)."""
    log = Path(tmp_path_factory.mktemp("b2")) / "b2.log"
    child, endpoint = start_loopback_b2(log, timeout_s=300.0)
    try:
        yield child.pid, endpoint
        assert not procs.exited(child), procs.log_tail(log)
    finally:
        procs.stop(child)


def test_the_mutator_is_reproducible_from_its_seed() -> None:
    """GIVEN two generators seeded alike and one seeded otherwise
    WHEN each draws 500 shots
    THEN the alike ones draw the same frames, the other does not, and every kind occurs."""
    first, again, other = draw(500, SEED), draw(500, SEED), draw(500, SEED + 1)
    kinds = {s.kind for s in first}
    assert [s.parts for s in first] == [s.parts for s in again]
    assert [s.parts for s in first] != [s.parts for s in other]
    assert kinds == {"map", "bytes", "valid", "random", "multipart"}


def test_the_oracle_agrees_with_the_service_core_on_every_frame() -> None:
    """GIVEN B2's socket-free service core and 3000 seeded fuzz messages from one client
    WHEN each is handled in turn
    THEN every reply (or its absence) is what the oracle derived from protocol.decode, and
    some of them are attributable ERRORs, some WELCOMEs and some HEADINGs."""
    service = B2Service(B2Config())
    has_session = False
    problems: list[str] = []
    seen: dict[str, int] = {}
    for index, shot in enumerate(draw(3000, SEED)):
        wanted = oracle.expect(shot.parts, has_session)
        reply = service.handle(b"fuzzer", list(shot.parts), 0.0, 0)
        if reply is None:
            if wanted.types and not wanted.optional:
                problems.append(f"{index}: no reply, expected {wanted}")
            continue
        problem = oracle.check_reply(wanted, reply)
        if problem is not None:
            problems.append(f"{index}: {problem}")
        code = oracle.error_code(reply)
        key = f"ERROR {code}" + (" answering" if wanted.answers is not None else "")
        name = key if code is not None else type(decode(reply)).__name__
        seen[name] = seen.get(name, 0) + 1
        has_session = has_session or oracle.opens_session(reply)
    assert problems == [], f"seed {SEED}"
    assert seen.get("ERROR bad_frame answering", 0) > 100
    assert seen.get("Welcome", 0) > 0
    assert seen.get("Heading", 0) > 0


@pytest.mark.slow
def test_a_short_campaign_gets_every_reply_right_and_the_good_client_is_served() -> None:
    """GIVEN a fresh auh-b2 and a good client served throughout, while 3000 seeded fuzz frames
    arrive from another DEALER in bursts of 0.25 s with pauses as long
    WHEN the campaign, the malicious sizes and a final probe have run
    THEN every fuzz reply matches the oracle in order with none lost, the good client lost no
    reply in or out of the bursts, B2 is alive and still steers a fresh client round the wall,
    and both p99 figures (in and out of the bursts) were measured."""
    result = runner.run(
        runner.FuzzOptions(
            frames=3000,
            seed=SEED,
            rate_hz=100.0,
            quiet_seconds=1.0,
            burst_s=0.25,
            malicious_rounds=5,
            oversized=2,
        )
    )
    print(fuzz_report.report(result))
    assert result["frames"] == 3000
    assert result["mismatch_count"] == 0, result["mismatches"]
    assert result["internal"] == 0, result["internal_frames"]
    assert result["lost"] == 0
    assert result["replies"] + result["expected_silent"] >= 3000
    assert result["b2_alive"]
    assert result["final_probe"]["welcome"] is True
    assert result["final_probe"]["mode"] == "avoiding"
    assert result["good_quiet"]["timeouts"] == 0
    assert result["good_fuzzed"]["timeouts"] == 0
    assert result["good_quiet"]["n"] > 0 and result["good_fuzzed"]["n"] > 0
    assert result["p99_ratio"] > 0.0


@pytest.mark.slow
def test_malicious_sizes_are_refused_and_memory_stays_flat(b2: tuple[int, str]) -> None:
    """GIVEN a live auh-b2 that has seen one round of every malicious size
    WHEN 200 more rounds (2400 frames: over 64 KiB, 512 KiB, nesting 20k-60k deep, str/bin/
    array/map/ext headers declaring 4 GiB) and 10 frames over libzmq's 1 MiB limit arrive
    THEN each frame under 1 MiB gets ERROR bad_frame with the decoder's reason, each over 1 MiB
    gets nothing (its sender is disconnected), B2's VmRSS grows by less than 2 MiB, and B2 still
    answers a fresh client."""
    pid, endpoint = b2
    malicious.send_malicious(endpoint, rounds=1, oversized=1)
    before = memory_kib(pid)
    sizes = malicious.send_malicious(endpoint, rounds=200, oversized=10)
    after = memory_kib(pid)
    print(f"VmRSS {before['VmRSS']} -> {after['VmRSS']} KiB, VmHWM {after['VmHWM']} KiB")
    names = [name for name, _ in malicious.malicious_frames()]
    assert sizes["unanswered"] == 0
    assert sizes["replies"] == {f"{name}:bad_frame": 200 for name in names}
    assert sizes["messages"]["over_64k"] == (
        f"frame: {MAX_FRAME_BYTES + 1} bytes, over the {MAX_FRAME_BYTES}-byte limit"
    )
    assert sizes["messages"]["deep_arrays"] == "frame: not msgpack (StackError)"
    assert sizes["messages"]["str32_4g"].startswith("frame: not msgpack")
    assert sizes["messages"]["ranges_bin32_4g"].startswith("frame: not msgpack")
    assert sizes["oversized_answered"] == 0
    assert after["VmRSS"] - before["VmRSS"] < 2048
    probe = good.probe(endpoint)
    assert probe["welcome"] is True and probe["mode"] == "avoiding"


@functools.cache
def _service_core() -> B2Service:
    """One service core shared by the hypothesis examples."""
    return B2Service(B2Config())


_SENDERS = itertools.count()
"""Each example speaks as a new client: a HELLO that one example gets WELCOMEd must not give the
next example's sender a session."""


@settings(max_examples=400, derandomize=True, deadline=None, database=None)
@given(frame=st.binary(max_size=600) | st.builds(mutator.mutate_map_packed, st.integers(0, 2**32)))
def test_the_service_core_answers_any_single_frame_with_what_the_oracle_says(frame: bytes) -> None:
    """GIVEN B2's service core with no session for the sender
    WHEN it handles any byte string, or any seeded structural mutation of a valid frame
    THEN it does not raise, and it answers exactly as the oracle derived from protocol.decode."""
    service = _service_core()
    wanted = oracle.expect((frame,), has_session=False)
    reply = service.handle(f"hypothesis-{next(_SENDERS)}".encode(), [frame], 0.0, 0)
    if not wanted.types:
        assert reply is None
    else:
        assert reply is not None
        assert oracle.check_reply(wanted, reply) is None
