"""The board-side recipe (opt/auh/bin/auh-install), run for real into a scratch root: releases,
the venv, config and unit in place, rollback and pruning."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
from deploy_helpers import (
    install_into,
    local_config,
    run_recipe,
    stage_board,
    staged_wheel,
)

pytestmark = pytest.mark.slow


def links(root: Path) -> tuple[str, str]:
    """(current, previous) link targets under ROOT/opt/auh ("" when absent)."""
    prefix = root / "opt/auh"
    return tuple(  # type: ignore[return-value]
        str((prefix / name).readlink()) if (prefix / name).is_symlink() else ""
        for name in ("current", "previous")
    )


def release_of(stage_root: Path) -> str:
    (env_file,) = stage_root.glob("opt/auh/releases/*/release.env")
    return env_file.parent.name


def test_b1_install_lays_out_a_release_that_runs(
    staged: dict[str, Path], installed: Callable[[str], Path]
) -> None:
    """GIVEN the staged B1 tree
    WHEN the recipe installs it into an empty root
    THEN current points at the release, whose venv sees the system packages and has auh-b1 from
    the wheel; config, unit and the recipe itself are in place, byte for byte the staged ones."""
    root = installed("b1")
    release = release_of(staged["b1"])
    assert links(root) == (f"releases/{release}", "")
    venv = root / "opt/auh/current/venv"
    assert "include-system-site-packages = true" in (venv / "pyvenv.cfg").read_text()
    assert (venv / "bin/auh-b1").is_file()
    probe = subprocess.run(
        [
            str(venv / "bin/python"),
            "-c",
            # find_spec, not import: this host's base interpreter has no Debian msgpack/pyzmq.
            "import importlib.metadata as m, importlib.util as u; "
            "print(m.version('auh-ccpp'), u.find_spec('controller_b1').origin)",
        ],
        cwd=root,  # not the source tree, which "-c" would put first on sys.path
        capture_output=True,
        text=True,
        check=True,
    )
    version, module = probe.stdout.split()
    assert version == "0.1.0"
    assert Path(module).resolve().is_relative_to(root / "opt/auh/releases" / release / "venv")
    for name in ("etc/auh/b1.toml", "etc/systemd/system/auh-b1.service", "opt/auh/bin/auh-install"):
        assert (root / name).read_bytes() == (staged["b1"] / name).read_bytes(), name
    kept = sorted(p.name for p in (root / "opt/auh/releases" / release).iterdir())
    assert kept == sorted(
        [".complete", "etc", "release.env", "venv", staged_wheel(staged["b1"]).name]
    )


def test_b2_install_brings_the_b2_extra(
    staged: dict[str, Path], installed: Callable[[str], Path]
) -> None:
    """GIVEN the staged B2 tree WHEN installed THEN its venv is a plain one that imports numba
    and numpy (the b2 extra) and has auh-b2."""
    venv = installed("b2") / "opt/auh/current/venv"
    assert "include-system-site-packages = false" in (venv / "pyvenv.cfg").read_text()
    assert (venv / "bin/auh-b2").is_file()
    probe = subprocess.run(
        [str(venv / "bin/python"), "-c", "import numba, numpy; print('ok')"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert probe.stdout.strip() == "ok", probe.stderr


def test_rollback_and_pruning(staged: dict[str, Path], tmp_path: Path) -> None:
    """GIVEN release A installed, then release B (the same wheel, another config)
    WHEN rolled back, rolled back again, then release C installed
    THEN B keeps A as previous; rollback makes A current with A's config (B previous); the second
    rollback undoes the first; installing C keeps only C and B; reinstalling C changes nothing."""
    wheel = staged_wheel(staged["b1"])
    stages = {}
    for name, scenario in (("A", "paper-p2p"), ("B", "paper-case1"), ("C", "paper-case2")):
        config = local_config("b1", tmp_path / f"{name}.toml", scenario=scenario)
        stages[name] = tmp_path / f"stage-{name}"
        stage_board("b1", stages[name], config=config, wheel=wheel)
    ids = {name: release_of(stage) for name, stage in stages.items()}
    assert len(set(ids.values())) == 3
    root = tmp_path / "root"
    config_file = root / "etc/auh/b1.toml"

    install_into(stages["A"], root)
    install_into(stages["B"], root)
    assert links(root) == (f"releases/{ids['B']}", f"releases/{ids['A']}")
    assert 'scenario = "paper-case1"' in config_file.read_text()

    result = run_recipe(stages["B"], root, "rollback")
    assert result.returncode == 0, result.stderr
    assert links(root) == (f"releases/{ids['A']}", f"releases/{ids['B']}")
    assert 'scenario = "paper-p2p"' in config_file.read_text()

    assert run_recipe(stages["B"], root, "rollback").returncode == 0
    assert links(root) == (f"releases/{ids['B']}", f"releases/{ids['A']}")

    install_into(stages["C"], root)
    assert links(root) == (f"releases/{ids['C']}", f"releases/{ids['B']}")
    assert sorted(p.name for p in (root / "opt/auh/releases").iterdir()) == sorted(
        [ids["B"], ids["C"]]
    )
    complete = root / "opt/auh/releases" / ids["C"] / ".complete"
    built_ns = complete.stat().st_mtime_ns
    install_into(stages["C"], root)
    assert links(root) == (f"releases/{ids['C']}", f"releases/{ids['B']}")
    assert complete.stat().st_mtime_ns == built_ns


def test_an_interrupted_build_is_redone(staged: dict[str, Path], tmp_path: Path) -> None:
    """GIVEN a release directory left without its completion mark (power cut mid-install)
    WHEN the same release is installed
    THEN the leftover is thrown away, the venv is built and the release marked complete."""
    root = tmp_path / "root"
    release_dir = root / "opt/auh/releases" / release_of(staged["b1"])
    (release_dir / "venv").mkdir(parents=True)
    (release_dir / "venv/half-written").write_text("x")
    install_into(staged["b1"], root)
    assert (release_dir / ".complete").is_file()
    assert not (release_dir / "venv/half-written").exists()
    assert (release_dir / "venv/bin/auh-b1").is_file()


def test_rollback_without_a_previous_release_fails(tmp_path: Path, staged: dict[str, Path]) -> None:
    """GIVEN a board with nothing installed WHEN rollback runs THEN it exits 1 and says why."""
    result = run_recipe(staged["b1"], tmp_path, "rollback")
    assert result.returncode == 1
    assert result.stderr == "auh-install: no previous release to roll back to\n"
