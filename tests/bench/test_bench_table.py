"""bench.table: the human tables and strict JSON."""

from __future__ import annotations

import json
import math

from bench import table


def test_render_aligns_columns_and_shows_missing_figures_as_dashes() -> None:
    """GIVEN two rows, one with a NaN and a None
    WHEN rendered
    THEN the first column is left-aligned, the others right-aligned, and the gaps read '-'."""
    text = table.render(
        ["", "p50 us", "n"], [["raw_tcp", 12.345, 200], ["decision", math.nan, None]]
    )
    assert text.splitlines() == [
        "          p50 us    n",
        "--------  ------  ---",
        "raw_tcp     12.3  200",
        "decision       -    -",
    ]


def test_json_safe_turns_nan_and_inf_into_null_everywhere() -> None:
    """GIVEN NaN and inf nested in dicts and lists
    WHEN made JSON-safe THEN strict JSON (allow_nan=False) accepts it with nulls in their place."""
    value = {"a": math.nan, "b": [1.5, math.inf, {"c": -math.inf}], "d": "x"}
    text = json.dumps(table.json_safe(value), allow_nan=False)
    assert json.loads(text) == {"a": None, "b": [1.5, None, {"c": None}], "d": "x"}
