"""``--version`` for every console script, from the installed package's metadata (stdlib only,
so B1 can use it).

The metadata is read only when ``--version`` is given: ``importlib.metadata`` (with the email,
zipfile and csv modules it pulls in) and reading the distribution's files cost B1 about 5 MB of
resident memory on every start otherwise.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

DISTRIBUTION = "auh-ccpp"


def package_version() -> str:
    """The installed distribution's version, or ``unknown`` when run from an uninstalled tree."""
    from importlib import metadata

    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "unknown"


class _VersionAction(argparse.Action):
    """argparse's ``version`` action, with the version looked up when it is asked for."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        kwargs.setdefault("help", "show the program's version and exit")
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: str | Sequence[Any] | None,
        option_string: str | None = None,
    ) -> None:
        # Standard output, as argparse's own version action writes it.
        sys.stdout.write(f"{parser.prog} {package_version()}\n")
        parser.exit()


def add_version_argument(parser: argparse.ArgumentParser) -> None:
    """``--version``: print ``PROG VERSION`` and exit 0."""
    parser.add_argument("--version", action=_VersionAction)
