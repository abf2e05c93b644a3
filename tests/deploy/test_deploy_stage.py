"""``auh-deploy stage``: what each board gets, byte for byte the same from the same tree."""

from __future__ import annotations

import os
import shlex
import shutil
import stat
import zipfile
from pathlib import Path

import pytest
from deploy_helpers import SOURCE, local_config, staged_wheel

from deploy import BOARDS
from deploy.cli import main
from deploy.stage import board_recipe, release_id, stage
from deploy.wheel import HOST_ONLY_PACKAGES, copy_build_inputs


def tree(root: Path) -> dict[str, tuple[int, int, bytes]]:
    """relative path -> (mode, mtime, bytes), every file and directory under ``root``."""
    out = {}
    for path in sorted(root.rglob("*")):
        info = path.lstat()
        data = path.read_bytes() if path.is_file() else b""
        out[str(path.relative_to(root))] = (stat.S_IMODE(info.st_mode), int(info.st_mtime), data)
    return out


def release_env(root: Path) -> dict[str, str]:
    (env_file,) = root.glob("opt/auh/releases/*/release.env")
    values = {}
    for line in env_file.read_text().splitlines():
        if line and not line.startswith("#"):
            key, _, value = line.partition("=")
            values[key] = " ".join(shlex.split(value))
    return values


def test_staging_twice_gives_identical_trees(tmp_path: Path) -> None:
    """GIVEN a clean source tree (a snapshot of this one, so an edit made during the run cannot
    come between the two stages)
    WHEN B1 is staged from it twice into new directories (two wheel builds from fresh copies)
    THEN both trees hold the same files with the same bytes, modes and mtimes."""
    source = tmp_path / "source"
    copy_build_inputs(SOURCE, source)
    shutil.copytree(
        SOURCE / "deploy", source / "deploy", ignore=shutil.ignore_patterns("__pycache__")
    )
    first_root, second_root = tmp_path / "first", tmp_path / "second"
    assert stage("b1", first_root, source) == stage("b1", second_root, source)
    first, second = tree(first_root), tree(second_root)
    assert sorted(first) == sorted(second)
    different = [name for name in first if first[name] != second[name]]
    assert different == []


@pytest.mark.parametrize("board", BOARDS)
def test_the_tree_holds_exactly_what_the_board_gets(staged: dict[str, Path], board: str) -> None:
    """GIVEN a staged tree
    WHEN its files are listed
    THEN it holds the config, the unit, the recipe, one release's wheel and release.env, and
    nothing else; config and unit are the shipped ones, the recipe is executable."""
    root = staged[board]
    env = release_env(root)
    release_dir = f"opt/auh/releases/{env['RELEASE']}"
    files = sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())
    assert files == sorted(
        [
            f"etc/auh/{board}.toml",
            f"etc/systemd/system/auh-{board}.service",
            "opt/auh/bin/auh-install",
            f"{release_dir}/release.env",
            f"{release_dir}/{env['WHEEL']}",
        ]
    )
    assert (root / f"etc/auh/{board}.toml").read_bytes() == (
        SOURCE / f"deploy/config/{board}.toml"
    ).read_bytes()
    unit = root / f"etc/systemd/system/auh-{board}.service"
    assert unit.read_bytes() == (SOURCE / f"deploy/systemd/auh-{board}.service").read_bytes()
    assert os.access(root / "opt/auh/bin/auh-install", os.X_OK)
    assert env["WHEEL"] == "auh_ccpp-0.1.0-py3-none-any.whl"
    assert env["RELEASE"].startswith("0.1.0-")
    assert env["BOARD"] == board
    assert (env["UNIT"], env["CONFIG"]) == (f"auh-{board}.service", f"{board}.toml")


def test_the_b1_tree_carries_no_host_only_code_or_tests(staged: dict[str, Path]) -> None:
    """GIVEN the staged B1 tree
    WHEN every file under its root is listed, and every member of every archive among them
    THEN no path lies in bench/, deploy/ or a tests/ directory or names a test module, no Python
    code lies outside the wheel, and the wheel's is all under the four packages the boards run."""
    root = staged["b1"]
    files = [p for p in root.rglob("*") if p.is_file()]
    members: list[Path] = []
    for path in files:
        if zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as archive:
                members += [Path(name) for name in archive.namelist()]
    assert members, "no wheel in the staged tree"
    in_tree = [path.relative_to(root) for path in files]
    paths = in_tree + members
    excluded = {*HOST_ONLY_PACKAGES, "tests"}
    assert [str(p) for p in paths if excluded & set(p.parts)] == []
    assert [str(p) for p in paths if p.name.startswith("test_") or p.name == "conftest.py"] == []
    assert [str(p) for p in in_tree if p.suffix in (".py", ".pyc")] == []
    code_tops = {p.parts[0] for p in members if p.suffix == ".py"}
    assert code_tops == {"protocol", "controller_b1", "avoider_b2", "sim"}


def test_b1_release_uses_debian_libraries_and_no_index(staged: dict[str, Path]) -> None:
    """GIVEN the B1 tree staged with the shipped config (backend "sim")
    WHEN its release.env is read
    THEN msgpack and pyzmq come from Debian (plus numpy for the sim backend), the venv sees the
    system packages, and pip installs the wheel alone without an index."""
    env = release_env(staged["b1"])
    assert env["APT_PACKAGES"] == "python3-venv python3-msgpack python3-zmq python3-numpy"
    assert env["VENV_OPTIONS"] == "--system-site-packages"
    assert env["PIP_OPTIONS"] == "--no-index --no-deps"
    assert env["PIP_EXTRAS"] == ""


def test_b2_release_installs_the_b2_extra(staged: dict[str, Path]) -> None:
    """GIVEN the B2 tree WHEN its release.env is read THEN pip installs the wheel with [b2]
    (numpy, numba from PyPI) into a plain venv."""
    env = release_env(staged["b2"])
    assert env["APT_PACKAGES"] == "python3-venv"
    assert env["VENV_OPTIONS"] == ""
    assert env["PIP_OPTIONS"] == ""
    assert env["PIP_EXTRAS"] == "[b2]"


def test_a_hardware_backend_drops_numpy_from_b1() -> None:
    """GIVEN a B1 config naming a driver backend instead of "sim"
    WHEN the recipe is derived
    THEN python3-numpy is not installed: only the simulator needs it."""
    recipe = board_recipe("b1", {"backend": "vehicle_drivers:make_backend"})
    assert recipe.apt_packages == ("python3-venv", "python3-msgpack", "python3-zmq")


def test_release_id_follows_every_staged_byte() -> None:
    """GIVEN the same files, and the same files with one config byte changed
    WHEN release ids are computed
    THEN equal inputs give equal ids (in any order) and the changed config a different one."""
    files = [("etc/auh/b1.toml", b'connect = "tcp://a:1"\n'), ("x.whl", b"wheel")]
    changed = [("etc/auh/b1.toml", b'connect = "tcp://a:2"\n'), ("x.whl", b"wheel")]
    assert release_id("0.1.0", files) == release_id("0.1.0", files[::-1])
    assert release_id("0.1.0", files) != release_id("0.1.0", changed)


def test_stage_refuses_a_non_empty_root(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """GIVEN a root that already holds a file
    WHEN auh-deploy stage is asked to use it
    THEN it exits 1 naming the directory, and the file is untouched."""
    (tmp_path / "keep").write_text("mine")
    code = main(["stage", "--board", "b1", "--root", str(tmp_path)])
    assert code == 1
    message = capsys.readouterr().err
    assert message == f"auh-deploy: {tmp_path}: not empty (stage into a new or empty directory)\n"
    assert (tmp_path / "keep").read_text() == "mine"


def test_stage_refuses_a_config_the_board_would_refuse(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a B1 config with an unknown key (a typo)
    WHEN it is staged
    THEN stage exits 1 with the board's own config error naming the key, and stages nothing."""
    config = local_config("b1", tmp_path / "b1.toml")
    config.write_text(config.read_text() + "realtme = true\n")
    root = tmp_path / "root"
    code = main(["stage", "--board", "b1", "--root", str(root), "--config", str(config)])
    assert code == 1
    message = capsys.readouterr().err
    assert message.startswith("auh-deploy: b1 config: ")
    assert "realtme" in message
    assert not root.exists()


def test_stage_ships_a_given_config_and_wheel(staged: dict[str, Path], tmp_path: Path) -> None:
    """GIVEN a site config for B2 (another link address) and the wheel built before
    WHEN staged with --config and --wheel
    THEN etc/auh/b2.toml holds exactly that config and the release that wheel."""
    config = local_config("b2", tmp_path / "site-b2.toml", bind="tcp://10.20.0.2:5555")
    root, wheel = tmp_path / "root", staged_wheel(staged["b1"])
    argv = ["stage", "--board", "b2", "--root", str(root), "--config", str(config)]
    assert main([*argv, "--wheel", str(wheel)]) == 0
    assert staged_wheel(root).read_bytes() == wheel.read_bytes()
    assert (root / "etc/auh/b2.toml").read_bytes() == config.read_bytes()
    assert 'bind = "tcp://10.20.0.2:5555"' in (root / "etc/auh/b2.toml").read_text()


def test_a_hardware_b1_release_ships_its_device_libraries(tmp_path: Path) -> None:
    """GIVEN B1's config with backend = "hardware"
    WHEN staged
    THEN apt adds Debian's pyserial, and the release holds pymavlink and brping as pure-Python
    wheels that release.env names for the recipe to install with the project's wheel."""
    from deploy import rootfs

    if not rootfs.pypi_reachable():
        pytest.skip("PyPI cannot be reached for the driver wheels")
    config = local_config("b1", tmp_path / "b1.toml", backend="hardware")
    root = tmp_path / "stage"
    stage("b1", root, SOURCE, config=config)
    env = release_env(root)
    assert env["APT_PACKAGES"] == "python3-venv python3-msgpack python3-zmq python3-serial"
    assert env["DRIVER_WHEELS"].split() == [
        "bluerobotics_ping-0.2.5-py3-none-any.whl",
        "pymavlink-2.4.43-py3-none-any.whl",
    ]
    for name in env["DRIVER_WHEELS"].split():
        assert (root / f"opt/auh/releases/{env['RELEASE']}" / name).is_file()
