"""MCAP (placeholder until the writer lands)."""

from __future__ import annotations

from pathlib import Path


def write_run_mcap(run_dir: Path, out: Path) -> None:
    raise NotImplementedError("MCAP export")
