"""Every file path that the code, configs and units name resolves: a comment pointing to a page or a
file that has moved or been folded into another is found here, not by a reader.

A reference is a path that starts with one of the project's top-level folders (``deploy/...``,
``tests/...``) or any name ending in ``.md`` (``README.md``); a ``.md`` name without a folder may
also be a sibling of the file naming it. A placeholder (an all-capitals name as in
``deploy/config/BOARD.toml`` or ``bN``, an f-string field ``{board}``, a ``<name>``) must match at
least one file. Absolute paths (``/etc/auh/b1.toml``) are the boards', not ours, and are not
checked.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOP_LEVEL = ("protocol", "controller_b1", "avoider_b2", "sim", "bench", "deploy", "gis", "tests")
"""Folders read, and the first names of the paths looked for (with ``OTHER_FOLDERS``)."""
OTHER_FOLDERS = (".ci", "requirements")
TOP_LEVEL_FILES = ("README.md", "ARCHITECTURE.md", "pyproject.toml", "Makefile", ".ci/run")
SUFFIXES = {".py", ".toml", ".service", ".md", ""}
"""Files read: code, configs, units, pages and extension-less scripts (deploy/auh-install)."""
THIS_FILE = Path(__file__).resolve()
"""Its own made-up references are the point of its tests, so it is not read."""

_AFTER = r"(?<![\w./~-])"
_TAIL = r"(?:/[\w.{}<>-]*[\w}>-])*"
PLACEHOLDER = re.compile(r"[a-z]?[A-Z]+")
TEMPLATE_FIELD = re.compile(r"\{[^}]*\}|<[^>]*>")
PLANNED = frozenset({"controller_b1/hardware"})
"""Named before they exist: the real drivers' folder, which the B1 rule already provides for."""


def reference_pattern(folders: Sequence[str]) -> re.Pattern[str]:
    """A path under one of ``folders``, or any ``*.md`` name, not inside a longer path or URL."""
    names = "|".join(re.escape(name) for name in folders)
    return re.compile(rf"{_AFTER}((?:{names}){_TAIL}|(?:[\w.-]+/)*[\w.-]*[\w-]\.md)\b")


def files_to_read(root: Path, top_level: Sequence[str], top_files: Sequence[str]) -> Iterator[Path]:
    for name in top_level:
        for path in sorted(root.joinpath(name).rglob("*")):
            if (
                path.is_file()
                and path.suffix in SUFFIXES
                and "__pycache__" not in path.parts
                and path.resolve() != THIS_FILE
            ):
                yield path
    yield from (root / name for name in top_files if (root / name).is_file())


def resolves(root: Path, referrer: Path, reference: str) -> bool:
    if reference in PLANNED or reference.startswith(tuple(f"{name}/" for name in PLANNED)):
        return True
    if (root / reference).exists():
        return True
    if "/" not in reference and (referrer.parent / reference).exists():
        return True
    if reference.endswith(".md"):
        return False
    pattern = "/".join(_as_glob(part) for part in reference.split("/"))
    return pattern != reference and any(root.glob(pattern))


def _as_glob(part: str) -> str:
    """``BOARD.toml`` -> ``*.toml``, ``auh-{board}.service`` -> ``auh-*.service``."""
    stem, dot, suffix = part.partition(".")
    stem = "*" if PLACEHOLDER.fullmatch(stem) else stem
    return TEMPLATE_FIELD.sub("*", stem + dot + suffix)


def broken_references(
    root: Path, top_level: Sequence[str] = TOP_LEVEL, top_files: Sequence[str] = TOP_LEVEL_FILES
) -> list[str]:
    """``file:line: reference`` for each reference that names nothing in the tree."""
    pattern = reference_pattern([*top_level, *OTHER_FOLDERS])
    broken = []
    for path in files_to_read(root, top_level, top_files):
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            broken += [
                f"{path.relative_to(root)}:{number}: {match}"
                for match in pattern.findall(line)
                if not resolves(root, path, match)
            ]
    return broken


def test_every_path_named_in_code_configs_and_units_exists() -> None:
    """GIVEN the packages, tests/, deploy/, README.md and the top-level build files
    WHEN every project path and every .md page they name is looked up
    THEN each exists (placeholders match at least one file)."""
    broken = broken_references(ROOT)
    assert broken == [], "references to nothing:\n" + "\n".join(broken)


def test_a_moved_page_a_missing_file_and_an_unmatched_placeholder_are_named(tmp_path: Path) -> None:
    """GIVEN a tree whose deploy/ files name a page folded into README.md, a page that was never
    written, a unit that does not exist and a placeholder no file matches, beside references that
    do resolve (a sibling page, a placeholder, an f-string field, an absolute board path, a URL)
    WHEN its references are checked THEN exactly the four broken ones are named, with their line."""
    (tmp_path / "README.md").write_text("See deploy/notes.md and deploy/cli.py.\n")
    (tmp_path / "deploy/config").mkdir(parents=True)
    (tmp_path / "deploy/systemd").mkdir()
    (tmp_path / "deploy/notes.md").write_text("")
    (tmp_path / "deploy/config/b1.toml").write_text(
        "# CURVE: see deploy/README-security.md.\n# Installed as /etc/auh/b1.toml.\n"
    )
    (tmp_path / "deploy/systemd/auh-b1.service").write_text("# ExecStart= is in ARCHITECTURE.md\n")
    (tmp_path / "deploy/cli.py").write_text(
        '"""Ships deploy/config/BOARD.toml and deploy/systemd/auh-b2.service (notes.md)."""\n'
        'UNIT = f"deploy/systemd/auh-{board}.service"\n'
        'HELP = "deploy/config/BOARD.yaml, https://example.org/deploy/gone.md, README.md"\n'
    )
    assert broken_references(tmp_path, ("deploy",), ("README.md",)) == [
        "deploy/cli.py:1: deploy/systemd/auh-b2.service",
        "deploy/cli.py:3: deploy/config/BOARD.yaml",
        "deploy/config/b1.toml:1: deploy/README-security.md",
        "deploy/systemd/auh-b1.service:1: ARCHITECTURE.md",
    ]
