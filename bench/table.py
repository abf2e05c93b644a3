"""Plain-text tables for the human side of every benchmark (the JSON is for machines)."""

from __future__ import annotations

import math
from collections.abc import Sequence


def cell(value: object, digits: int = 1) -> str:
    """A value as a table cell: floats with ``digits`` decimals, NaN and None as '-'."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def render(headers: Sequence[str], rows: Sequence[Sequence[object]], digits: int = 1) -> str:
    """Left-aligned first column, right-aligned others, one header rule."""
    text = [[str(h) for h in headers], *[[cell(v, digits) for v in row] for row in rows]]
    widths = [max(len(row[i]) for row in text) for i in range(len(headers))]

    def line(row: list[str]) -> str:
        first = row[0].ljust(widths[0])
        rest = (value.rjust(width) for value, width in zip(row[1:], widths[1:], strict=True))
        return "  ".join([first, *rest]).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(text[0]), rule, *(line(row) for row in text[1:])])


def json_safe(value: object) -> object:
    """``value`` with every NaN/inf float replaced by None, so the JSON is strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    return value
