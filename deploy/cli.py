"""``auh-deploy``: stage and push a release to the boards (B1 i.MX6Q ARMv7, B2 Jetson aarch64).

``stage`` builds the wheel from the source tree and lays out, under a directory, exactly the files a
board gets, as an overlay of the board's filesystem::

    etc/auh/bN.toml                         the board's config
    etc/systemd/system/auh-bN.service       the unit
    opt/auh/bin/auh-install                 the board-side install recipe (a POSIX sh script)
    opt/auh/releases/ID/release.env         what the recipe installs, and how
    opt/auh/releases/ID/auh_ccpp-...whl     the wheel

The same source tree gives the same bytes every time: the wheel is built from a copy of the build
inputs with normalised modes and ``SOURCE_DATE_EPOCH`` fixed (the last commit's time), and every
staged file gets that time as its mtime.

``keys`` makes the boards' CURVE key pairs (see :mod:`deploy.keys`).

``push`` stages, copies the tree to the board with rsync over ssh, runs the recipe there, then
``systemctl daemon-reload``, ``enable`` and ``restart``. ``rollback`` makes the previous release
current again. ``--dry-run`` prints every command and runs none.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from protocol.tomlconf import ConfigError, read_toml

BOARDS = ("b1", "b2")

REMOTE_STAGE = "/var/tmp/auh-deploy-{board}"
"""Where push copies the staged tree on the board (kept between pushes, so rsync sends only what
changed)."""

REMOTE_RECIPE = "/opt/auh/bin/auh-install"
"""Where the recipe installs itself on the board (rollback runs it from there)."""

DEFAULT_EPOCH = 315532800
"""1980-01-01T00:00:00Z, the earliest time a zip (wheel) can hold: used outside a git checkout."""

BUILD_INPUT_FILES = ("pyproject.toml", "setup.cfg", "setup.py", "MANIFEST.in")
BUILD_INPUT_PREFIXES = ("README", "LICENSE", "COPYING")
SKIPPED_DIRS = {"__pycache__", "tests", "build", "dist"}
HOST_ONLY_PACKAGES = ("bench", "deploy")
"""Top-level packages that run only on a developer's host (the benchmarks, this tool): a board's
wheel is built without them, and without the console scripts that point into them."""
SKIPPED_SUFFIXES = (".pyc", ".pyo", ".nbi", ".nbc")


class DeployError(RuntimeError):
    """A stage or push that cannot go on; the message says what and where."""


@dataclass(frozen=True)
class BoardRecipe:
    """How one board installs a release (written into release.env for the recipe).

    B1 (Debian armhf, no compiler, no PyPI): msgpack and pyzmq from Debian, a venv that sees them
    (``--system-site-packages``), and the wheel alone (``--no-index --no-deps``). The sim backend
    also needs Debian's numpy. B2 (JetPack, aarch64): a plain venv and the wheel with its ``b2``
    extra (numpy, numba) from PyPI.
    """

    board: str
    apt_packages: tuple[str, ...]
    venv_options: tuple[str, ...]
    pip_options: tuple[str, ...]
    pip_extras: str

    @property
    def unit(self) -> str:
        return f"auh-{self.board}.service"

    @property
    def config(self) -> str:
        return f"{self.board}.toml"


def board_recipe(board: str, config: dict[str, object]) -> BoardRecipe:
    """The install recipe of ``board`` for its parsed config ``config``."""
    if board == "b1":
        packages = ["python3-venv", "python3-msgpack", "python3-zmq"]
        if config.get("backend", "sim") == "sim":
            packages.append("python3-numpy")
        return BoardRecipe(
            board="b1",
            apt_packages=tuple(packages),
            venv_options=("--system-site-packages",),
            pip_options=("--no-index", "--no-deps"),
            pip_extras="",
        )
    if board == "b2":
        return BoardRecipe(
            board="b2",
            apt_packages=("python3-venv",),
            venv_options=(),
            pip_options=(),
            pip_extras="[b2]",
        )
    raise DeployError(f"unknown board {board!r} (known: {', '.join(BOARDS)})")


def check_config(board: str, path: Path) -> None:
    """Load ``path`` with the board's own config loader, so a config the board would refuse (a
    typo, a value out of range) stops the stage here, not at the board's next start."""
    if board == "b1":
        from controller_b1.config import load_config
    else:
        from avoider_b2.config import load_config
    try:
        load_config(path)
    except (ConfigError, ValueError) as exc:
        raise DeployError(f"{board} config: {exc}") from None


def find_source_tree(start: Path | None = None) -> Path:
    """The project's source tree: the directory holding pyproject.toml and deploy/.

    By default the tree this module was loaded from (an editable install), else the current
    directory or one of its parents.
    """
    candidates = [Path(__file__).resolve().parent.parent]
    here = (start or Path.cwd()).resolve()
    candidates += [here, *here.parents]
    for candidate in candidates:
        if (candidate / "pyproject.toml").is_file() and (candidate / "deploy").is_dir():
            return candidate
    raise DeployError("no source tree (pyproject.toml and deploy/) here; pass --source DIR")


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


def release_env(recipe: BoardRecipe, release: str, wheel_name: str) -> str:
    """release.env: the shell assignments the recipe sources (values quoted for sh)."""
    values = {
        "BOARD": recipe.board,
        "RELEASE": release,
        "WHEEL": wheel_name,
        "UNIT": recipe.unit,
        "CONFIG": recipe.config,
        "APT_PACKAGES": " ".join(recipe.apt_packages),
        "VENV_OPTIONS": " ".join(recipe.venv_options),
        "PIP_OPTIONS": " ".join(recipe.pip_options),
        "PIP_EXTRAS": recipe.pip_extras,
    }
    lines = ["# Written by auh-deploy stage; read by opt/auh/bin/auh-install."]
    lines += [f"{key}={shlex.quote(value)}" for key, value in values.items()]
    return "\n".join(lines) + "\n"


def release_id(version: str, parts: Sequence[tuple[str, bytes]]) -> str:
    """``VERSION-HASH``: HASH is the first 12 hex digits of SHA-256 over every staged file
    (name and bytes), so a changed config or unit is a new release too."""
    digest = hashlib.sha256()
    for name, data in sorted(parts):
        digest.update(name.encode() + b"\0" + len(data).to_bytes(8, "big") + data)
    return f"{version}-{digest.hexdigest()[:12]}"


def _wheel_version(wheel: Path) -> str:
    # Wheel names are NAME-VERSION-...; the version never holds a dash.
    return wheel.name.split("-")[1]


def stage(
    board: str,
    root: Path,
    source: Path,
    config: Path | None = None,
    wheel: Path | None = None,
) -> str:
    """Lay out under ``root`` (absent or empty) what ``board`` gets; returns the release id.

    ``wheel``: ship this wheel (one built before, e.g. for the other board) instead of building.
    """
    if board not in BOARDS:
        raise DeployError(f"unknown board {board!r} (known: {', '.join(BOARDS)})")
    if root.exists() and any(root.iterdir()):
        raise DeployError(f"{root}: not empty (stage into a new or empty directory)")
    deploy_dir = source / "deploy"
    config_path = config or deploy_dir / "config" / f"{board}.toml"
    check_config(board, config_path)
    recipe = board_recipe(board, read_toml(config_path))
    config_bytes = config_path.read_bytes()
    epoch = source_date_epoch(source)
    with tempfile.TemporaryDirectory(prefix="auh-deploy-wheel-") as tmp:
        if wheel is None:
            wheel = build_wheel(source, Path(tmp), epoch)
        elif not wheel.is_file() or wheel.suffix != ".whl":
            raise DeployError(f"{wheel}: not a wheel file")
        files: dict[str, tuple[bytes, int]] = {
            f"etc/auh/{recipe.config}": (config_bytes, 0o644),
            f"etc/systemd/system/{recipe.unit}": (
                (deploy_dir / "systemd" / recipe.unit).read_bytes(),
                0o644,
            ),
            "opt/auh/bin/auh-install": ((deploy_dir / "auh-install").read_bytes(), 0o755),
        }
        wheel_bytes = wheel.read_bytes()
        wheel_name = wheel.name
    parts = [(name, data) for name, (data, _) in files.items()] + [(wheel_name, wheel_bytes)]
    release = release_id(_wheel_version(Path(wheel_name)), parts)
    release_dir = f"opt/auh/releases/{release}"
    files[f"{release_dir}/{wheel_name}"] = (wheel_bytes, 0o644)
    files[f"{release_dir}/release.env"] = (release_env(recipe, release, wheel_name).encode(), 0o644)
    _write_tree(root, files, epoch)
    return release


def _write_tree(root: Path, files: dict[str, tuple[bytes, int]], epoch: int) -> None:
    """Write ``files`` (relative path -> (bytes, mode)) under ``root``, all dated ``epoch``."""
    directories = {root}
    for name, (data, mode) in sorted(files.items()):
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        path.chmod(mode)
        os.utime(path, (epoch, epoch))
        directories.update(path.parents[: len(PurePosixPath(name).parts) - 1])
    for directory in sorted(directories, key=lambda p: len(p.parts), reverse=True):
        directory.chmod(0o755)
        os.utime(directory, (epoch, epoch))


def _remote(host: str, argv: Sequence[str]) -> list[str]:
    """``ssh HOST 'COMMAND'``, with sudo unless the remote user is root."""
    user = host.split("@", 1)[0] if "@" in host else ""
    command = list(argv) if user == "root" else ["sudo", *argv]
    return ["ssh", host, shlex.join(command)]


def push_commands(board: str, host: str, root: Path) -> list[list[str]]:
    """Every command ``push`` runs after staging into ``root``, in order."""
    remote_stage = REMOTE_STAGE.format(board=board)
    unit = f"auh-{board}.service"
    recipe = f"{remote_stage}/opt/auh/bin/auh-install"
    return [
        ["rsync", "-rlpt", "--checksum", "--delete", f"{root}/", f"{host}:{remote_stage}/"],
        _remote(host, ["sh", recipe, "install", remote_stage]),
        _remote(host, ["systemctl", "daemon-reload"]),
        _remote(host, ["systemctl", "enable", unit]),
        _remote(host, ["systemctl", "restart", unit]),
    ]


def rollback_commands(board: str, host: str) -> list[list[str]]:
    """Every command ``rollback`` runs: the previous release goes live and the unit restarts."""
    unit = f"auh-{board}.service"
    return [
        _remote(host, ["sh", REMOTE_RECIPE, "rollback"]),
        _remote(host, ["systemctl", "daemon-reload"]),
        _remote(host, ["systemctl", "restart", unit]),
    ]


def _stage_command(board: str, root: Path, config: Path | None) -> list[str]:
    command = ["auh-deploy", "stage", "--board", board, "--root", str(root)]
    return [*command, "--config", str(config)] if config else command


def _run(commands: Sequence[Sequence[str]], dry_run: bool) -> None:
    for command in commands:
        print(shlex.join(command), flush=True)
        if not dry_run:
            result = subprocess.run(list(command), check=False)
            if result.returncode != 0:
                raise DeployError(f"failed with exit code {result.returncode}: {command[0]}")


def _check_host(host: str) -> str:
    user, _, address = host.rpartition("@")
    if not address or ("@" in host and not user) or host.startswith("-"):
        raise DeployError(f"--host {host!r}: expected USER@ADDRESS")
    return host


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="auh-deploy", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def board_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--board", required=True, choices=BOARDS)
        p.add_argument("--source", type=Path, help="source tree (default: this project's)")

    p = sub.add_parser("stage", help="build the wheel and lay out what a board gets")
    board_options(p)
    p.add_argument("--root", required=True, type=Path, help="new or empty directory")
    p.add_argument("--config", type=Path, help="config to ship (default: deploy/config/BOARD.toml)")
    p.add_argument("--wheel", type=Path, help="ship this wheel instead of building one")

    p = sub.add_parser("push", help="stage, copy to the board, install, restart the unit")
    board_options(p)
    p.add_argument("--host", required=True, help="USER@ADDRESS of the board (ssh)")
    p.add_argument("--root", type=Path, help="stage here (default: build/auh-deploy/BOARD)")
    p.add_argument("--config", type=Path, help="config to ship (default: deploy/config/BOARD.toml)")
    p.add_argument("--dry-run", action="store_true", help="print every command, run none")

    p = sub.add_parser("rollback", help="make the previous release current and restart the unit")
    p.add_argument("--board", required=True, choices=BOARDS)
    p.add_argument("--host", required=True, help="USER@ADDRESS of the board (ssh)")
    p.add_argument("--dry-run", action="store_true", help="print every command, run none")

    p = sub.add_parser("keys", help="CURVE key pairs for the B1-B2 link, laid out per board")
    p.add_argument("--out", required=True, type=Path, help="directory to write the keys into")
    p.add_argument(
        "--board",
        default="both",
        choices=(*BOARDS, "both"),
        help="make a pair for this board only (rotation), or both (default)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "keys":
        from deploy import keys

        boards = BOARDS if args.board == "both" else (args.board,)
        try:
            made = keys.generate(args.out, boards)
        except (keys.KeysError, OSError) as exc:
            print(f"auh-deploy: {exc}", file=sys.stderr)
            return 1
        sys.stdout.write(keys.instructions(args.out, made))
        return 0
    try:
        if args.command == "stage":
            source = args.source or find_source_tree()
            release = stage(args.board, args.root, source, args.config, args.wheel)
            print(f"staged {args.board} release {release} under {args.root}")
        elif args.command == "push":
            host = _check_host(args.host)
            source = args.source or find_source_tree()
            root = args.root or source / "build" / "auh-deploy" / args.board
            print(shlex.join(_stage_command(args.board, root, args.config)), flush=True)
            if not args.dry_run:
                if args.root is None and root.exists():
                    shutil.rmtree(root)
                stage(args.board, root, source, args.config)
            _run(push_commands(args.board, host, root), args.dry_run)
        else:
            _run(rollback_commands(args.board, _check_host(args.host)), args.dry_run)
    except DeployError as exc:
        print(f"auh-deploy: {exc}", file=sys.stderr)
        return 1
    return 0
