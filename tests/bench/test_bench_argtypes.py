"""bench.argtypes: counts and positive numbers at their boundaries."""

from __future__ import annotations

import argparse

import pytest

from bench.argtypes import count, positive


def test_positive_takes_any_number_above_zero_only() -> None:
    """GIVEN 1e-9, 0.5 and 100 WHEN read THEN they pass; 0, -1 and nan are refused by name."""
    assert positive("1e-9") == 1e-9
    assert positive("0.5") == 0.5
    assert positive("100") == 100.0
    for text in ("0", "-1", "nan"):
        with pytest.raises(argparse.ArgumentTypeError, match=f"expected a number > 0, got {text}"):
            positive(text)


def test_count_takes_integers_from_one() -> None:
    """GIVEN 1 and 100000 WHEN read THEN they pass; 0 and -5 are refused; 1.5 is not an int."""
    assert count("1") == 1
    assert count("100000") == 100_000
    for text in ("0", "-5"):
        with pytest.raises(
            argparse.ArgumentTypeError, match=f"expected an integer >= 1, got {text}"
        ):
            count(text)
    with pytest.raises(ValueError):
        count("1.5")
