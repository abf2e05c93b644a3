"""``--version`` for every console script, from the installed package's metadata (stdlib only,
so B1 can use it)."""

from __future__ import annotations

import argparse
from importlib import metadata

DISTRIBUTION = "auh-ccpp"


def package_version() -> str:
    """The installed distribution's version, or ``unknown`` when run from an uninstalled tree."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "unknown"


def add_version_argument(parser: argparse.ArgumentParser) -> None:
    """``--version``: print ``PROG VERSION`` and exit 0."""
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
