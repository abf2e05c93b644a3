"""The B1 rule, in seconds: ``protocol`` and ``controller_b1`` import only the standard library,
msgpack and pyzmq (and tomli on Python 3.10, as pyproject.toml says).

tests/deploy/test_deploy_arm.py proves the same on ARMv7 with Debian's libraries, but only under
qemu and minutes into the run. Here two layers, both on the host:

- every import statement in B1's files, read with ``ast``: imports inside functions too, which
  importing a module never runs (those under ``if TYPE_CHECKING:`` never run at all and are left
  out). ``controller_b1/hardware/`` (the real drivers) may also import the
  device libraries, and only it; ruff's TID251 cannot say that, so this is where it is enforced.
- what importing every B1 module in a fresh interpreter really loads, which also catches what an
  allowed import pulls in. Each offending module is named with the chain of modules that imported
  it. The hardware drivers need their device libraries to import, so they are only read, not
  imported.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from import_statements import runnable_imports

ROOT = Path(__file__).resolve().parents[1]
B1_PACKAGES = ("protocol", "controller_b1")
B1_LIBRARIES = frozenset({"msgpack", "zmq"})
TOMLI = frozenset({"tomli"}) if sys.version_info < (3, 11) else frozenset()
"""tomli stands in for tomllib before 3.11, behind a version check that reading cannot follow."""
DEVICE_LIBRARIES = frozenset({"brping", "pymavlink", "serial"})
HARDWARE = "controller_b1.hardware"
"""The real drivers, the only B1 code that may import a device library."""


def b1_allowed(packages: Iterable[str] = B1_PACKAGES) -> frozenset[str]:
    """Top-level modules B1 may load at run time on this interpreter."""
    return frozenset(sys.stdlib_module_names) | B1_LIBRARIES | TOMLI | frozenset(packages)


def static_violations(
    root: Path, packages: Sequence[str], allowed: frozenset[str], hardware: str
) -> list[str]:
    """Every absolute import in the packages' files that can run (at any depth, not under
    ``if TYPE_CHECKING:``) whose top-level module is not allowed, as ``path:line: name``; files of
    the ``hardware`` package may also import the device libraries. Relative imports stay inside
    the package and are always allowed."""
    found = []
    hardware_dir = root.joinpath(*hardware.split("."))
    for package in packages:
        for path in sorted(root.joinpath(package).rglob("*.py")):
            ok = allowed | DEVICE_LIBRARIES if path.is_relative_to(hardware_dir) else allowed
            for node, _ in runnable_imports(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                found += [
                    f"{path.relative_to(root)}:{node.lineno}: {name}"
                    for name in names
                    if name.split(".")[0] not in ok
                ]
    return found


# Runs as ``python -I -c CHECKER SPEC`` so that nothing the test process has imported counts. A
# finder first on sys.meta_path sees every import that is not already done and records who asked:
# the first frame above the import machinery. Modules loaded before the walk (interpreter start-up,
# .pth files) are not B1's doing and are left out.
CHECKER = r"""
import importlib
import json
import pkgutil
import sys

spec = json.loads(sys.argv[1])
sys.path[:0] = spec["path"]
MACHINERY = {"importlib", "_frozen_importlib", "_frozen_importlib_external", "zipimport"}
importers = {}


class RecordImporter:
    def find_spec(self, fullname, path=None, target=None):
        if fullname not in importers:
            frame = sys._getframe(1)
            while frame is not None and (
                str(frame.f_globals.get("__name__")).partition(".")[0] in MACHINERY
            ):
                frame = frame.f_back
            importers[fullname] = "?" if frame is None else str(frame.f_globals.get("__name__"))
        return None


def skipped(name):
    return any(name == skip or name.startswith(skip + ".") for skip in spec["skip"])


def walk(package_name, imported, errors):
    package = importlib.import_module(package_name)
    imported.append(package_name)
    for info in pkgutil.iter_modules(package.__path__, package_name + "."):
        if skipped(info.name):
            continue
        try:
            if info.ispkg:
                walk(info.name, imported, errors)
            else:
                importlib.import_module(info.name)
                imported.append(info.name)
        except Exception as exc:
            errors.append(f"{info.name}: {type(exc).__name__}: {exc}")


def chain(name, top_level):
    links = []
    while name in importers and len(links) < 20:
        name = importers[name]
        links.append(name)
        if name.partition(".")[0] in top_level:
            break
    return links


sys.meta_path.insert(0, RecordImporter())
before = set(sys.modules)
imported, errors = [], []
for package_name in spec["packages"]:
    walk(package_name, imported, errors)
allowed = set(spec["allowed"])
# Cython-built extensions (pyzmq's backend) put bookkeeping entries such as cython_runtime into
# sys.modules themselves; no import asked for those, and they have no spec.
loaded = {
    name
    for name in set(sys.modules) - before
    if name in importers or getattr(sys.modules[name], "__spec__", None) is not None
}
offending = sorted({name.partition(".")[0] for name in loaded} - allowed)
violations = {name: chain(name, spec["packages"]) for name in offending}
print(json.dumps({"imported": imported, "errors": errors, "violations": violations}))
"""


def run_checker(
    packages: Sequence[str], allowed: Iterable[str], path: Sequence[Path], skip: Sequence[str]
) -> dict[str, Any]:
    """Import every module of ``packages`` (less the ``skip`` subpackages) in a fresh interpreter
    with ``path`` first on sys.path. Returns the modules imported, the import errors, and for each
    top-level module loaded that is not in ``allowed`` its importers, nearest first."""
    spec = {
        "packages": list(packages),
        "allowed": sorted(allowed),
        "path": [str(p) for p in path],
        "skip": list(skip),
    }
    result = subprocess.run(
        [sys.executable, "-I", "-c", CHECKER, json.dumps(spec)],
        cwd=path[0],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    report: dict[str, Any] = json.loads(result.stdout)
    return report


def describe(violations: dict[str, list[str]]) -> str:
    return "; ".join(
        f"{name} imported by {' <- '.join(importers) or '?'}"
        for name, importers in violations.items()
    )


def test_every_import_statement_in_b1_is_stdlib_msgpack_or_pyzmq() -> None:
    """GIVEN every .py file under protocol/ and controller_b1/ (hardware/ with its device
    libraries) WHEN each import statement is read, inside functions too
    THEN every imported top-level module is stdlib, msgpack, zmq, tomli (the 3.10 fallback) or
    B1's own."""
    allowed = b1_allowed() | {"tomli"}
    found = static_violations(ROOT, B1_PACKAGES, allowed, HARDWARE)
    assert found == [], "B1 imports beyond the stdlib, msgpack and pyzmq: " + ", ".join(found)


def test_importing_all_of_b1_in_a_fresh_interpreter_loads_nothing_else() -> None:
    """GIVEN a fresh interpreter WHEN every module of protocol and controller_b1 is imported
    (hardware drivers aside) THEN each imports without error and sys.modules then holds no
    top-level module but the standard library's, msgpack, zmq (tomli on 3.10) and B1's own."""
    report = run_checker(B1_PACKAGES, b1_allowed(), [ROOT], skip=[HARDWARE])
    assert report["errors"] == []
    assert report["violations"] == {}, describe(report["violations"])
    assert {"protocol.codec", "controller_b1.main", "controller_b1.__main__"} <= set(
        report["imported"]
    )


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def _fake_tree(tmp_path: Path) -> Path:
    """A package ``b1fake`` that breaks the rule in each way, beside two fake third-party modules:
    ``fakeradio`` (which itself imports ``fakeheavy``) and ``fakedevice`` (a device library)."""
    _write(tmp_path / "fakeheavy.py", "")
    _write(tmp_path / "fakeradio/__init__.py", "import fakeheavy\n")
    _write(tmp_path / "fakedevice.py", "")
    _write(tmp_path / "b1fake/__init__.py", "import json\n")
    _write(tmp_path / "b1fake/link.py", "import zmq\n\nimport fakeradio\n")
    _write(tmp_path / "b1fake/grid.py", "from numpy import zeros\n")
    _write(tmp_path / "b1fake/late.py", "def later():\n    import numba\n")
    _write(
        tmp_path / "b1fake/typed.py",
        "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    import numpy\n",
    )
    _write(tmp_path / "b1fake/hardware/__init__.py", "")
    _write(tmp_path / "b1fake/hardware/sounder.py", "import fakedevice\nimport serial\n")
    _write(tmp_path / "b1fake/hardware/grid.py", "import numpy\n")
    return tmp_path


def test_the_reading_catches_a_banned_import_even_inside_a_function(tmp_path: Path) -> None:
    """GIVEN b1fake importing a third-party module, numpy at module level, numba inside a function,
    numpy under TYPE_CHECKING, and in its hardware/ a device library, another third-party module
    and numpy WHEN its import statements are read with serial as a device library
    THEN each banned import that can run is named with its file and line; serial in hardware/ and
    the TYPE_CHECKING import (which never runs) are not."""
    root = _fake_tree(tmp_path)
    found = static_violations(root, ["b1fake"], b1_allowed(["b1fake"]), "b1fake.hardware")
    assert found == [
        "b1fake/grid.py:1: numpy",
        "b1fake/hardware/grid.py:1: numpy",
        "b1fake/hardware/sounder.py:1: fakedevice",
        "b1fake/late.py:2: numba",
        "b1fake/link.py:3: fakeradio",
    ]


def test_the_fresh_interpreter_names_each_offender_and_who_imported_it(tmp_path: Path) -> None:
    """GIVEN b1fake on a temporary sys.path, whose link imports fakeradio (which imports fakeheavy)
    and whose grid imports numpy WHEN the checker imports all of b1fake but its hardware
    THEN it reports fakeheavy <- fakeradio <- b1fake.link, fakeradio <- b1fake.link and numpy
    <- b1fake.grid; numba, imported only inside a function, and the skipped hardware drivers
    load nothing."""
    root = _fake_tree(tmp_path)
    report = run_checker(["b1fake"], b1_allowed(["b1fake"]), [root], skip=["b1fake.hardware"])
    assert report["errors"] == []
    assert report["violations"] == {
        "fakeheavy": ["fakeradio", "b1fake.link"],
        "fakeradio": ["b1fake.link"],
        "numpy": ["b1fake.grid"],
    }
    assert describe({"numpy": ["b1fake.grid"]}) == "numpy imported by b1fake.grid"
    assert "b1fake.hardware" not in report["imported"]
