"""bench.fuzz.mutator: seed frames of every type and mutations reproducible from their seed."""

from __future__ import annotations

import itertools
import random

import msgpack

from bench.fuzz import mutator
from protocol import TYPE_NAMES, decode

SEED = 20240611


def test_every_seed_message_is_a_valid_frame_of_its_own_type() -> None:
    """GIVEN the seed messages WHEN packed as wire maps and decoded THEN each decodes back to an
    equal message, and HELLO, RANGES, DECIDE, HEARTBEAT, ERROR, HEADING and WELCOME all occur."""
    messages = mutator.seed_messages()
    for message, raw in zip(messages, mutator.seed_maps(), strict=True):
        assert decode(mutator.pack(raw)) == message
    assert {TYPE_NAMES[type(m)] for m in messages} == {
        "HELLO",
        "RANGES",
        "DECIDE",
        "HEARTBEAT",
        "ERROR",
        "HEADING",
        "WELCOME",
    }


def test_the_structural_mutation_is_a_function_of_its_seed() -> None:
    """GIVEN seeds 0..199 WHEN each is mutated twice THEN both draws are the same bytes, and the
    200 seeds give well over 100 different frames, each still a msgpack map."""
    frames = [mutator.mutate_map_packed(seed) for seed in range(200)]
    assert frames == [mutator.mutate_map_packed(seed) for seed in range(200)]
    assert len(set(frames)) > 100
    assert all(isinstance(msgpack.unpackb(f, strict_map_key=False), dict) for f in frames)


def test_the_byte_mutation_is_a_function_of_its_generator() -> None:
    """GIVEN one encoded RANGES and two generators seeded alike, one seeded otherwise
    WHEN each mutates it 300 times
    THEN the alike ones give the same bytes, the other does not, and most differ from the
    original frame."""
    frame = mutator.pack(mutator.seed_maps()[1])

    def draw(seed: int) -> list[bytes]:
        rng = random.Random(seed)
        return [mutator.mutate_bytes(frame, rng) for _ in range(300)]

    first = draw(SEED)
    assert first == draw(SEED)
    assert first != draw(SEED + 1)
    assert sum(f != frame for f in first) > 250


def test_the_shot_stream_is_reproducible_and_draws_every_kind() -> None:
    """GIVEN two shot streams seeded alike WHEN 500 shots are drawn from each
    THEN they are the same, every kind occurs, and only multipart shots have two parts."""

    def draw(seed: int) -> list[mutator.Shot]:
        stream = mutator.shots(random.Random(seed), mutator.seed_maps())
        return list(itertools.islice(stream, 500))

    first = draw(SEED)
    assert first == draw(SEED)
    assert {s.kind for s in first} == {"map", "bytes", "valid", "random", "multipart"}
    assert all((len(s.parts) == 2) == (s.kind == "multipart") for s in first)
