"""JetPack's Python: everything the B2 wheel depends on resolves to binary aarch64 wheels for
CPython 3.10, as pip on the Jetson (JetPack 6: Ubuntu 22.04, Python 3.10) would pick them.

The requirements are read from pyproject.toml (the core ones and the ``b2`` extra), their markers
evaluated for the Jetson; pip resolves them with their dependencies (``install --dry-run
--report``, wheels only, for the platform :mod:`deploy.rootfs` installs B2's wheels for), so
nothing is installed and only metadata is fetched. Skipped only when PyPI cannot be reached.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from deploy_helpers import SOURCE
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from deploy import rootfs

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

pytestmark = pytest.mark.slow

JETPACK_PYTHON = "3.10"
JETSON = {
    "python_version": JETPACK_PYTHON,
    "python_full_version": f"{JETPACK_PYTHON}.12",
    "platform_machine": "aarch64",
    "platform_system": "Linux",
    "sys_platform": "linux",
    "os_name": "posix",
    "implementation_name": "cpython",
    "platform_python_implementation": "CPython",
}
"""The marker environment of JetPack 6's python3 (Ubuntu 22.04's 3.10.12)."""


def b2_requirements() -> list[str]:
    """The core dependencies and the ``b2`` extra of pyproject.toml that apply on the Jetson,
    without their markers."""
    project = tomllib.loads((SOURCE / "pyproject.toml").read_text())["project"]
    wanted = []
    for line in [*project["dependencies"], *project["optional-dependencies"]["b2"]]:
        requirement = Requirement(line)
        if requirement.marker is None or requirement.marker.evaluate(
            {**default_environment(), **JETSON}
        ):
            requirement.marker = None
            wanted.append(str(requirement))
    return wanted


def resolve(requirements: list[str], scratch: Path) -> list[dict]:
    """pip's report of what it would install for the Jetson: one item per distribution.

    Fails naming the requirement pip found no such wheel for; skips when PyPI is unreachable."""
    report = scratch / "report.json"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--disable-pip-version-check",
            "install",
            "--dry-run",
            "--ignore-installed",
            "--quiet",
            "--report",
            str(report),
            "--target",
            str(scratch / "target"),
            *rootfs.pip_options(rootfs.ARM64, JETPACK_PYTHON),
            *requirements,
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    if result.returncode != 0:
        if not rootfs.pypi_reachable():
            pytest.skip(f"PyPI cannot be reached: {result.stderr.strip()[-300:]}")
        missing = re.search(r"No matching distribution found for (\S+)", result.stderr)
        if missing:
            pytest.fail(
                f"{missing.group(1)}: no binary aarch64 wheel for CPython {JETPACK_PYTHON} "
                f"and glibc 2.35\n{result.stderr[-2000:]}"
            )
        pytest.fail(f"pip could not resolve {requirements}:\n{result.stderr[-2000:]}")
    return json.loads(report.read_text())["install"]


def test_the_b2_requirements_come_from_pyproject() -> None:
    """GIVEN pyproject.toml WHEN B2's requirements are read for the Jetson THEN they are the
    core ones (tomli too, for Python 3.10) and the b2 extra's numpy and numba."""
    names = {canonicalize_name(Requirement(line).name) for line in b2_requirements()}
    assert names == {"msgpack", "pyzmq", "tomli", "numpy", "numba"}


def test_every_b2_dependency_has_an_aarch64_wheel_for_jetpacks_python(tmp_path: Path) -> None:
    """GIVEN every requirement of the B2 wheel on the Jetson (pyproject's core and b2 extra)
    WHEN pip resolves them, with their dependencies, for CPython 3.10 on aarch64, wheels only
    THEN each one is installed from a wheel for that Python and that machine (or a pure one),
    numba with its llvmlite."""
    wanted = b2_requirements()
    installed = resolve(wanted, tmp_path)
    wheels = {
        canonicalize_name(item["metadata"]["name"]): item["download_info"]["url"].rsplit("/", 1)[1]
        for item in installed
    }
    print("\n".join(f"{name}: {wheel}" for name, wheel in sorted(wheels.items())))
    for line in wanted:
        assert canonicalize_name(Requirement(line).name) in wheels, line
    assert "llvmlite" in wheels
    for name, wheel in wheels.items():
        assert wheel.endswith(".whl"), f"{name}: {wheel}"
        python, abi, machine = wheel.removesuffix(".whl").split("-")[-3:]
        assert python in ("cp310", "py3", "py2.py3") or abi == "abi3", wheel
        assert "aarch64" in machine or machine == "any", wheel


def test_a_dependency_without_such_a_wheel_fails_naming_it(tmp_path: Path) -> None:
    """GIVEN a requirement released before aarch64 wheels or CPython 3.10 existed (llvmlite
    0.30.0 ships sdists and x86 wheels only)
    WHEN resolved as B2's are THEN the check fails, naming that requirement."""
    with pytest.raises(pytest.fail.Exception, match=r"^llvmlite==0\.30\.0: no binary"):
        resolve(["llvmlite==0.30.0"], tmp_path)
