"""The boards' wheel: built from a clean copy of the source tree, the same bytes every time, and
without host-only code.

The wheel is built from a copy of the build inputs with normalised modes and ``SOURCE_DATE_EPOCH``
fixed (the last commit's time). The copy leaves out :data:`HOST_ONLY_PACKAGES` and the console
scripts that point into them.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from deploy import DeployError

DEFAULT_EPOCH = 315532800
"""1980-01-01T00:00:00Z, the earliest time a zip (wheel) can hold: used outside a git checkout."""

BUILD_INPUT_FILES = ("pyproject.toml", "setup.cfg", "setup.py", "MANIFEST.in")
BUILD_INPUT_PREFIXES = ("README", "LICENSE", "COPYING")
SKIPPED_DIRS = {"__pycache__", "tests", "build", "dist"}
HOST_ONLY_PACKAGES = ("bench", "deploy", "gis")
"""Top-level packages that run only on a developer's host (the benchmarks, this tool, the mission
and log converters of ``auh-mission`` with their pyproj, shapely and mcap): a board's
wheel is built without them, and without the console scripts that point into them."""
SKIPPED_SUFFIXES = (".pyc", ".pyo", ".nbi", ".nbc")


def source_date_epoch(source: Path, environ: dict[str, str] | None = None) -> int:
    """The build time every staged file carries: ``$SOURCE_DATE_EPOCH``, else the last commit's
    time in ``source``, else :data:`DEFAULT_EPOCH`."""
    env = os.environ if environ is None else environ
    if env.get("SOURCE_DATE_EPOCH", "").isdigit():
        return int(env["SOURCE_DATE_EPOCH"])
    try:
        result = subprocess.run(
            ["git", "-C", str(source), "log", "-1", "--format=%ct"],
            capture_output=True,
            text=True,
            check=False,
        )
    except OSError:
        return DEFAULT_EPOCH
    stamp = result.stdout.strip()
    return int(stamp) if result.returncode == 0 and stamp.isdigit() else DEFAULT_EPOCH


def _is_build_input(path: Path) -> bool:
    name = path.name
    if path.is_dir():
        return (
            name not in SKIPPED_DIRS
            and name not in HOST_ONLY_PACKAGES
            and (path / "__init__.py").is_file()
        )
    return name in BUILD_INPUT_FILES or name.startswith(BUILD_INPUT_PREFIXES)


def copy_build_inputs(source: Path, dest: Path) -> None:
    """Copy what the wheel is built from (pyproject.toml, README, the top-level packages) to
    ``dest``, leaving out caches, with modes normalised (0644 files, 0755 directories) so the
    wheel does not depend on the checkout's umask or on stray bytecode."""
    for entry in sorted(source.iterdir()):
        if entry.name.startswith(".") or not _is_build_input(entry):
            continue
        if entry.name == "pyproject.toml":
            _write_normalised(dest / entry.name, board_pyproject(entry.read_text(encoding="utf-8")))
            continue
        if entry.is_file():
            _copy_normalised(entry, dest / entry.name)
            continue
        for path in sorted(entry.rglob("*")):
            relative = path.relative_to(source)
            if path.is_dir() or set(relative.parts) & SKIPPED_DIRS:
                continue
            if path.name.startswith(".") or path.name.endswith(SKIPPED_SUFFIXES):
                continue
            _copy_normalised(path, dest / relative)


def board_pyproject(text: str) -> str:
    """pyproject.toml as a board's wheel is built from it: the console scripts whose entry point
    lies in a host-only package are left out, so a board never gets a command that cannot import.

    Works line by line on the ``[project.scripts]`` table (``name = "module:function"``), which
    is the only place pyproject.toml names a host-only package's code."""
    out: list[str] = []
    table = ""
    for line in text.splitlines(keepends=True):
        stripped = line.strip()
        if stripped.startswith("["):
            table = stripped
        elif table == "[project.scripts]" and "=" in stripped:
            target = stripped.partition("=")[2].strip().strip("\"'")
            if target.split(".")[0].split(":")[0] in HOST_ONLY_PACKAGES:
                continue
        out.append(line)
    return "".join(out)


def _write_normalised(dst: Path, text: str) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True, mode=0o755)
    dst.write_text(text, encoding="utf-8")
    dst.chmod(0o644)


def _copy_normalised(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True, mode=0o755)
    shutil.copyfile(src, dst)
    dst.chmod(0o644)


def build_wheel(source: Path, out_dir: Path, epoch: int) -> Path:
    """Build the project's wheel from a clean copy of ``source`` into ``out_dir``; returns it."""
    with tempfile.TemporaryDirectory(prefix="auh-deploy-src-") as tmp:
        src = Path(tmp) / "src"
        copy_build_inputs(source, src)
        env = dict(os.environ, SOURCE_DATE_EPOCH=str(epoch), PYTHONDONTWRITEBYTECODE="1")
        command = [sys.executable, "-m", "build", "--wheel", "--outdir", str(out_dir), str(src)]
        result = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
        if result.returncode != 0:
            tail = "\n".join((result.stdout + result.stderr).splitlines()[-20:])
            raise DeployError(f"wheel build failed ({shlex.join(command)}):\n{tail}")
    wheels = sorted(out_dir.glob("*.whl"))
    if len(wheels) != 1:
        raise DeployError(f"wheel build left {len(wheels)} wheels in {out_dir}")
    return wheels[0]


def wheel_version(wheel: Path) -> str:
    """The version in a wheel's file name."""
    # Wheel names are NAME-VERSION-...; the version never holds a dash.
    return wheel.name.split("-")[1]
