"""The boards' wheel (deploy.wheel): the packages the boards run, and nothing of the host's."""

from __future__ import annotations

import zipfile
from pathlib import Path

from deploy_helpers import SOURCE

from deploy.wheel import HOST_ONLY_PACKAGES, board_pyproject


def test_the_wheel_holds_the_packages_and_no_tests(staged: dict[str, Path]) -> None:
    """GIVEN the staged wheel
    WHEN its members are listed
    THEN it has the four packages, the scenarios and the console scripts, and no tests, bytecode
    or numba cache files."""
    (wheel,) = staged["b1"].glob("opt/auh/releases/*/*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        entry_points = archive.read("auh_ccpp-0.1.0.dist-info/entry_points.txt").decode()
    tops = {name.split("/", 1)[0] for name in names}
    assert {"protocol", "controller_b1", "avoider_b2", "sim"} <= tops
    assert "sim/scenarios/paper-p2p.toml" in names
    assert "controller_b1/main.py" in names
    assert not [n for n in names if n.startswith("tests/") or n.endswith((".pyc", ".nbi", ".nbc"))]
    assert "auh-b1 = controller_b1.main:main" in entry_points
    assert "auh-b2 = avoider_b2.main:main" in entry_points


def test_the_wheel_carries_no_host_only_code(staged: dict[str, Path]) -> None:
    """GIVEN the staged wheel (the same one both boards get)
    WHEN its members and console scripts are listed
    THEN neither the benchmarks, the deploy tool nor the mission tools are in it, and no script
    points into them, while the host's own install (this tree) does have them."""
    (wheel,) = staged["b1"].glob("opt/auh/releases/*/*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        entry_points = archive.read("auh_ccpp-0.1.0.dist-info/entry_points.txt").decode()
    tops = {name.split("/", 1)[0] for name in names}
    assert tops.isdisjoint(HOST_ONLY_PACKAGES), sorted(tops)
    assert "auh-bench" not in entry_points
    assert "auh-deploy" not in entry_points
    assert "auh-mission" not in entry_points
    assert "auh-sil = sim.sil:main" in entry_points
    for package in HOST_ONLY_PACKAGES:
        assert (SOURCE / package / "__init__.py").is_file()


def test_board_pyproject_drops_only_host_only_scripts() -> None:
    """GIVEN a pyproject with board and host-only console scripts
    WHEN rewritten for a board's wheel
    THEN exactly the scripts pointing into bench/ or deploy/ are gone, everything else stays."""
    text = (
        '[project.scripts]\nauh-b1 = "controller_b1.main:main"\nauh-bench = "bench.cli:main"\n'
        "auh-deploy = 'deploy.cli:main'\n\n[tool.x]\nbench = \"deploy.cli:main\"\n"
    )
    assert board_pyproject(text) == (
        '[project.scripts]\nauh-b1 = "controller_b1.main:main"\n\n[tool.x]\n'
        'bench = "deploy.cli:main"\n'
    )
