"""No import cycles among the project's modules (protocol, controller_b1, avoider_b2, sim, bench,
deploy, gis), read statically with ``ast`` so that nothing is imported.

An edge A -> B is an ``import``/``from ... import`` in A naming B: relative imports resolved,
``from pkg import name`` going to ``pkg.name`` when that is a module and to ``pkg`` otherwise, and
importing ``a.b.c`` from outside package ``a`` also going to ``a`` and ``a.b``, whose ``__init__``
runs first. Imports inside functions count: they run when the function does, and a cycle through one
still ties the two modules together (neither can be read, tested or split off alone, and the late
import only hides the half-initialised module it would otherwise hit). Imports under
``if TYPE_CHECKING:`` do not count: they never run.
"""

from __future__ import annotations

import ast
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

from import_statements import runnable_imports

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("protocol", "controller_b1", "avoider_b2", "sim", "bench", "deploy", "gis")


@dataclass(frozen=True)
class Import:
    """Where module A imports module B: ``path:line``, and whether inside a function."""

    where: str
    in_function: bool

    def __str__(self) -> str:
        return f"{self.where}, in a function" if self.in_function else self.where


Graph = dict[str, dict[str, Import]]


def module_files(root: Path, packages: Sequence[str]) -> dict[str, Path]:
    """Dotted module name -> file, for every .py file of the packages."""
    modules = {}
    for package in packages:
        for path in sorted(root.joinpath(package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def _targets(
    node: ast.Import | ast.ImportFrom, name: str, is_package: bool, modules: dict[str, Path]
) -> list[str]:
    """The project modules an import statement in module ``name`` names."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if node.level:
        package = name if is_package else name.rpartition(".")[0]
        parts = package.split(".")[: len(package.split(".")) - (node.level - 1)]
        base = ".".join([*parts, node.module] if node.module else parts)
    else:
        base = node.module or ""
    return [
        f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
        for alias in node.names
    ]


def import_graph(root: Path, packages: Sequence[str]) -> Graph:
    """module -> {imported project module: where (the first such import)}."""
    modules = module_files(root, packages)
    graph: Graph = {name: {} for name in modules}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        own_packages = {name.rsplit(".", i)[0] for i in range(name.count(".") + 1)}
        tree = ast.parse(path.read_text(), str(path))
        for node, in_function in runnable_imports(tree):
            where = Import(f"{path.relative_to(root)}:{node.lineno}", in_function)
            for target in _targets(node, name, is_package, modules):
                # Importing a.b.c runs a and a.b first, unless this module is inside them already.
                parts = target.split(".")
                implied = [".".join(parts[:i]) for i in range(1, len(parts))]
                for module in [*implied, target]:
                    if (
                        module in modules
                        and module != name
                        and not (module in own_packages and module != target)
                    ):
                        graph[name].setdefault(module, where)
    return graph


def strongly_connected(graph: Graph) -> list[list[str]]:
    """Tarjan's strongly connected components of more than one module, each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph[node]:
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(found)


def shortest_cycle(graph: Graph, component: list[str]) -> list[str]:
    """A shortest cycle through the component's first module, staying inside the component."""
    start, members = component[0], set(component)
    came_from: dict[str, str] = {}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        for target in sorted(graph[node]):
            if target == start:
                path = [node]
                while path[-1] != start:
                    path.append(came_from[path[-1]])
                return [*reversed(path), start]
            if target in members and target not in came_from:
                came_from[target] = node
                queue.append(target)
    raise AssertionError(f"no cycle through {start} in {component}")


def describe(graph: Graph, cycle: list[str]) -> str:
    """``a -> b (a.py:3) -> a (b.py:9, in a function)``."""
    steps = [cycle[0]]
    steps += [f"{b} ({graph[a][b]})" for a, b in pairwise(cycle)]
    return " -> ".join(steps)


def cycles(root: Path, packages: Sequence[str]) -> list[str]:
    """One line per import cycle: its modules and a shortest cycle with the imports that make it."""
    graph = import_graph(root, packages)
    return [
        f"{', '.join(component)}: {describe(graph, shortest_cycle(graph, component))}"
        for component in strongly_connected(graph)
    ]


def test_the_project_has_no_import_cycle() -> None:
    """GIVEN every module of the six packages WHEN their imports (in functions too) form a graph
    THEN it has no cycle; a failure names each cycle and the import lines that close it."""
    graph = import_graph(ROOT, PACKAGES)
    assert set(PACKAGES) <= set(graph)
    assert sum(len(targets) for targets in graph.values()) > len(graph)
    found = cycles(ROOT, PACKAGES)
    assert found == [], "import cycles:\n" + "\n".join(found)


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_cycles_are_found_through_functions_relative_imports_and_package_inits(
    tmp_path: Path,
) -> None:
    """GIVEN a tiny tree with three cycles (a module-level import answered by a function-level
    relative one; a package __init__ importing a submodule that imports the package back with
    ``from .. import``; a module importing ``other.y``, whose package __init__ imports the module)
    and a pair tied only under TYPE_CHECKING
    WHEN its cycles are sought THEN exactly the three are named, each with its import lines."""
    _write(tmp_path / "cyc/__init__.py", "")
    _write(tmp_path / "cyc/a.py", "from cyc import b\n")
    _write(tmp_path / "cyc/b.py", "import json\n\n\ndef later():\n    from . import a\n")
    _write(
        tmp_path / "cyc/c.py",
        "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    from cyc import d\n",
    )
    _write(tmp_path / "cyc/d.py", "from cyc.c import thing\n")
    _write(tmp_path / "cyc/sub/__init__.py", "from .e import E\n")
    _write(tmp_path / "cyc/sub/e.py", "from .. import sub\n")
    _write(tmp_path / "cyc/x.py", "from other.y import thing\n")
    _write(tmp_path / "other/__init__.py", "from cyc import x\n")
    _write(tmp_path / "other/y.py", "from cyc.sub import E\n")

    assert cycles(tmp_path, ["cyc", "other"]) == [
        "cyc.a, cyc.b: cyc.a -> cyc.b (cyc/a.py:1) -> cyc.a (cyc/b.py:5, in a function)",
        "cyc.sub, cyc.sub.e: cyc.sub -> cyc.sub.e (cyc/sub/__init__.py:1) "
        "-> cyc.sub (cyc/sub/e.py:1)",
        "cyc.x, other: cyc.x -> other (cyc/x.py:1) -> cyc.x (other/__init__.py:1)",
    ]


def test_a_module_importing_its_own_package_members_is_no_cycle(tmp_path: Path) -> None:
    """GIVEN pkg/__init__.py importing nothing and pkg.a importing pkg.b by its absolute name
    WHEN the graph is built THEN pkg.a -> pkg.b is an edge and pkg.a -> pkg (whose __init__ is
    already running when pkg.a is) is not, so there is no cycle; an explicit ``from pkg import
    name`` of a package attribute does go to pkg."""
    _write(tmp_path / "pkg/__init__.py", "from pkg.b import VALUE\n")
    _write(tmp_path / "pkg/a.py", "import pkg.b\n")
    _write(tmp_path / "pkg/b.py", "VALUE = 1\n")
    _write(tmp_path / "pkg/c.py", "from pkg import VALUE\n")
    graph = import_graph(tmp_path, ["pkg"])
    assert {name: set(targets) for name, targets in graph.items()} == {
        "pkg": {"pkg.b"},
        "pkg.a": {"pkg.b"},
        "pkg.b": set(),
        "pkg.c": {"pkg"},
    }
    assert cycles(tmp_path, ["pkg"]) == []
