"""Argument types of the ``auh-bench`` options: a bad value is refused by argparse, naming it,
before anything starts."""

from __future__ import annotations

import argparse


def positive(text: str) -> float:
    """A number > 0 (durations, rates)."""
    value = float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return value


def count(text: str) -> int:
    """An integer >= 1 (frames, repeats, clients)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return value
