"""The modules of ``pipeline`` import one another without a cycle (issue 25).

The graph is built from the source, not by importing it: every ``import`` and ``from ... import``
anywhere in a module counts, inside functions and ``if TYPE_CHECKING:`` blocks included, since
an import inside a function is still a dependency (it only runs later). Relative imports are
resolved against the module's package, and ``from package import name`` where the package
exports ``name`` lazily (:func:`pipeline._lazy.lazy_exports`) points at the module that defines
``name``. Importing a submodule also runs its parents' ``__init__``, but an ``__init__`` that
imports only :mod:`pipeline._lazy` depends on nothing else, so parents add no edge here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pipeline

ROOT = Path(pipeline.__file__).resolve().parent


def module_files() -> dict[str, Path]:
    """Dotted name -> source file of every module of ``pipeline`` (a package by its ``__init__``)."""
    found = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = ("pipeline", *path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def lazy_table(tree: ast.Module) -> dict[str, str]:
    """name -> module of a package's ``lazy_exports(__name__, {module: [names]})`` call, if any."""
    table = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "lazy_exports" and len(node.args) == 2:
            exports = node.args[1]
            if isinstance(exports, ast.Dict):
                for key, value in zip(exports.keys, exports.values):
                    if isinstance(key, ast.Constant) and isinstance(value, ast.List):
                        table.update({elt.value: key.value for elt in value.elts if isinstance(elt, ast.Constant)})
    return table


def import_graph() -> dict[str, set[str]]:
    """Module -> the ``pipeline`` modules it imports (anywhere in its source)."""
    files = module_files()
    trees = {name: ast.parse(path.read_text(encoding="utf-8"), str(path)) for name, path in files.items()}
    lazy = {name: lazy_table(tree) for name, tree in trees.items()}
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, tree in trees.items():
        package = name if files[name].name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    source = ".".join([*base, *([node.module] if node.module else [])])
                else:
                    source = node.module or ""
                for alias in node.names:
                    full = f"{source}.{alias.name}"
                    if full in files:  # ``from package import module``
                        targets.append(full)
                    elif alias.name in lazy.get(source, {}):  # a lazily exported name: its module
                        targets.append(lazy[source][alias.name])
                    else:
                        targets.append(source)
            for target in targets:
                # ``import pipeline.a.b`` names the deepest module of the package that exists
                while target and target not in files:
                    target = target.rpartition(".")[0]
                if target.startswith("pipeline") and target != name:
                    graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as its modules in import order (the first repeated at the end), or None."""
    state: dict[str, int] = {}  # 1 = on the current path, 2 = done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (found := visit(start)):
            return found
    return None


def test_graph_sees_imports_inside_functions_and_lazy_exports():
    graph = import_graph()
    # inside a function: pipeline.cli imports pipeline.config in main()
    assert "pipeline.config" in graph["pipeline.cli"]
    # a lazily exported name resolves to the module defining it
    table = lazy_table(ast.parse((ROOT / "metrics" / "__init__.py").read_text()))
    assert table["aggregate_conditions"] == "pipeline.metrics.aggregate"


def test_find_cycle_reports_the_modules_of_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_pipeline_has_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
