"""``auh-deploy stage``: lay out, under a directory, exactly the files a board gets, as an overlay
of the board's filesystem::

    etc/auh/bN.toml                         the board's config
    etc/systemd/system/auh-bN.service       the unit
    opt/auh/bin/auh-install                 the board-side install recipe (a POSIX sh script)
    opt/auh/releases/ID/release.env         what the recipe installs, and how
    opt/auh/releases/ID/auh_ccpp-...whl     the wheel
    opt/auh/releases/ID/*-py3-none-any.whl  B1's device libraries, for backend = "hardware"

The same source tree gives the same bytes every time: the wheel is reproducible (see
:mod:`deploy.wheel`) and every staged file gets the build time as its mtime.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from deploy import BOARDS, DeployError
from deploy.wheel import build_wheel, source_date_epoch, wheel_version
from protocol.tomlconf import ConfigError, read_toml

DRIVER_WHEELS = ("pymavlink==2.4.43", "bluerobotics-ping==0.2.5")
"""B1's hardware backend's device libraries, as pure-Python wheels (B1 has no compiler and no
PyPI): pymavlink 2.4.43 is the newest with a py3-none-any wheel (later ones ship only CPython
builds); without fastcrc it computes its CRCs in Python, and lxml is only for generating
dialects. brping needs pyserial, which Debian ships (python3-serial); its "future" requirement
is never imported on Python 3, so both install with --no-deps."""


def fetch_driver_wheels(dest: Path, requirements: Sequence[str] = DRIVER_WHEELS) -> list[Path]:
    """Download the pure-Python wheels of ``requirements`` (no dependencies) into ``dest``.
    Raises DeployError when pip cannot get them (no network, no such wheel)."""
    dest.mkdir(parents=True, exist_ok=True)
    result = subprocess.run(
        [
            sys.executable, "-m", "pip", "download", "--quiet", "--disable-pip-version-check",
            "--no-deps", "--only-binary=:all:", "--platform", "any", "--implementation", "py",
            "--python-version", "3.11", "--dest", str(dest), *requirements,
        ],
        capture_output=True,
        text=True,
        check=False,
    )  # fmt: skip
    if result.returncode != 0:
        raise DeployError(f"cannot download {' '.join(requirements)}: {result.stderr[-400:]}")
    names = {r.split("==")[0].replace("-", "_").lower() for r in requirements}
    found = sorted(p for p in dest.glob("*.whl") if p.name.split("-")[0].lower() in names)
    if len(found) != len(names):
        raise DeployError(f"{dest}: expected wheels of {', '.join(sorted(names))}, found {found}")
    return found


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
    driver_wheels: tuple[str, ...] = ()
    """Requirements shipped as wheels in the release and installed with the project's."""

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
        backend = config.get("backend", "sim")
        if backend == "sim":
            packages.append("python3-numpy")
        if backend == "hardware":
            packages.append("python3-serial")
        return BoardRecipe(
            board="b1",
            apt_packages=tuple(packages),
            venv_options=("--system-site-packages",),
            pip_options=("--no-index", "--no-deps"),
            pip_extras="",
            driver_wheels=DRIVER_WHEELS if backend == "hardware" else (),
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
    # Imported here: staging one board needs only that board's config module.
    load_config: Callable[[Path], object]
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


def release_env(
    recipe: BoardRecipe, release: str, wheel_name: str, driver_wheels: Sequence[str] = ()
) -> str:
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
        "DRIVER_WHEELS": " ".join(driver_wheels),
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
        drivers = {
            path.name: path.read_bytes()
            for path in (
                fetch_driver_wheels(Path(tmp) / "drivers", recipe.driver_wheels)
                if recipe.driver_wheels
                else []
            )
        }
    parts = [(name, data) for name, (data, _) in files.items()] + [(wheel_name, wheel_bytes)]
    parts += list(drivers.items())
    release = release_id(wheel_version(Path(wheel_name)), parts)
    release_dir = f"opt/auh/releases/{release}"
    files[f"{release_dir}/{wheel_name}"] = (wheel_bytes, 0o644)
    for name, data in drivers.items():
        files[f"{release_dir}/{name}"] = (data, 0o644)
    env = release_env(recipe, release, wheel_name, sorted(drivers))
    files[f"{release_dir}/release.env"] = (env.encode(), 0o644)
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
