"""The import statements of a module that can run, read with ``ast``: for the checks that read the
project's imports without importing it (tests/test_imports.py, tests/test_import_cycles.py)."""

from __future__ import annotations

import ast
from collections.abc import Iterator


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def runnable_imports(tree: ast.Module) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool]]:
    """Every import statement in source order, with whether it sits inside a function. Those under
    ``if TYPE_CHECKING:`` are left out (their ``else`` is kept): they never run."""
    stack: list[tuple[ast.AST, bool]] = [(tree, False)]
    while stack:
        node, in_function = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node, in_function
            continue
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            children: list[ast.AST] = list(node.orelse)
        else:
            children = list(ast.iter_child_nodes(node))
        nested = in_function or isinstance(
            node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda
        )
        stack += [(child, nested) for child in reversed(children)]
