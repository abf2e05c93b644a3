"""The random draws of the world generator, stable across runs, platforms and Python versions.

A world's stream is seeded from ``(family, seed)`` through SHA-256 (Python's ``hash()`` of a
string is salted per process, so it cannot be used). Only :meth:`random.Random.random` is ever
called: it is the one method whose sequence Python promises to keep for a given seed, while
``randint``, ``choice`` and ``shuffle`` have changed between versions. Every other draw here is
built on it.
"""

from __future__ import annotations

import hashlib
import random
from collections.abc import Sequence
from typing import TypeVar

T = TypeVar("T")


def stream_seed(family: str, seed: int) -> int:
    """The 64-bit seed of the stream of ``(family, seed)``: the first 8 bytes of
    SHA-256 of ``"{family}:{seed}"``, big-endian."""
    digest = hashlib.sha256(f"{family}:{seed}".encode()).digest()
    return int.from_bytes(digest[:8], "big")


class Draw:
    """Random draws for one world. ``Draw(family, seed)`` always gives the same sequence."""

    def __init__(self, family: str, seed: int) -> None:
        self._random = random.Random(stream_seed(family, seed))

    def unit(self) -> float:
        """Uniform in [0, 1)."""
        return self._random.random()

    def uniform(self, low: float, high: float) -> float:
        """Uniform in [low, high)."""
        return low + (high - low) * self._random.random()

    def integer(self, low: int, high: int) -> int:
        """Uniform integer in [low, high], both included."""
        return low + min(high - low, int(self._random.random() * (high - low + 1)))

    def chance(self, probability: float) -> bool:
        """True with ``probability``."""
        return self._random.random() < probability

    def pick(self, options: Sequence[T]) -> T:
        """One of ``options``, each equally likely."""
        return options[min(len(options) - 1, int(self._random.random() * len(options)))]

    def angle_deg(self) -> float:
        """A direction uniform in [0, 360) degrees."""
        return 360.0 * self._random.random()
