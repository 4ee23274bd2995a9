"""Check that the imports inside roadmu point down one layer order and form no cycle.

Usage: ``python tools/import_order.py``; prints every offending import and exits 1 when it finds
any. The modules are read with ast, never imported, so every import counts: those at the top, those
inside functions (lazy imports) and those under ``TYPE_CHECKING``. A module may import its own
package's modules and anything in a lower layer; two packages of one layer are peers and import
neither each other nor anything above. docs/architecture.md shows the same order
(tests/test_import_order.py keeps the two equal).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Import name -> folder: the installed package roadmu maps two of its subpackages elsewhere (pyproject.toml).
PACKAGES = {
    "roadmu": ROOT / "roadmu",
    "roadmu.estimator": ROOT / "fmu_src" / "estimator",
    "roadmu.training": ROOT / "training",
}
# Lowest first: a module imports only from its own layer's package or from the layers before it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("roadmu.estimator",),
    ("roadmu.paths",),
    ("roadmu.fmi",),
    ("roadmu.scenarios",),
    ("roadmu.data",),
    ("roadmu.cosim",),
    ("roadmu.evaluation",),
    ("roadmu.report", "roadmu.training"),
    ("roadmu.bench", "roadmu.sweep"),
    ("roadmu.commands",),
    ("roadmu.cli",),
)
ROOT_PACKAGE = "roadmu"  # the empty top package: in no layer, importing nothing

Graph = Mapping[str, Iterable[str]]


def module_files() -> dict[str, Path]:
    """Every module of the packages by its dotted name (a package by its ``__init__.py``)."""
    modules = {}
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join([package, *parts])] = path
    return modules


def _resolve(name: str, modules: Mapping[str, Path]) -> str | None:
    """The scanned module an imported name lives in: itself, else its longest scanned prefix."""
    while name:
        if name in modules:
            return name
        name = name.rpartition(".")[0]
    return None


def imports_of(name: str, path: Path, modules: Mapping[str, Path]) -> set[str]:
    """The scanned modules that module ``name`` (file ``path``) imports, wherever the import sits."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        found |= {m for m in (_resolve(t, modules) for t in targets) if m is not None and m != name}
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules it imports, over every scanned module."""
    modules = module_files()
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def layer_of(module: str, layers: Sequence[Sequence[str]] = LAYERS) -> tuple[int, str] | None:
    """(layer index, the layer's package or module ``module`` belongs to); None: in no layer."""
    for index, layer in enumerate(layers):
        for entry in layer:
            if module == entry or module.startswith(entry + "."):
                return index, entry
    return None


def upward_imports(graph: Graph, layers: Sequence[Sequence[str]] = LAYERS) -> list[str]:
    """Every import against the order, and every module in no layer, one line each."""
    problems = []
    for module in sorted(graph):
        own = layer_of(module, layers)
        if own is None:
            if module != ROOT_PACKAGE or graph[module]:
                problems.append(f"{module}: in no layer of LAYERS (tools/import_order.py)")
            continue
        for target in sorted(graph[module]):
            other = layer_of(target, layers)
            if other is None or other[1] == own[1] or other[0] < own[0]:
                continue
            where = "a peer" if other[0] == own[0] else "a higher layer"
            problems.append(f"{module} imports {target}, {where} ({other[1]} is not below {own[1]})")
    return problems


def cycles(graph: Graph) -> list[list[str]]:
    """The import cycles: each strongly connected set of two or more modules, as one cycle through it."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(module: str) -> None:  # Tarjan's algorithm
        index[module] = low[module] = len(index)
        stack.append(module)
        for target in sorted(graph.get(module, ())):
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = []
            while not component or component[-1] != module:
                component.append(stack.pop())
            if len(component) > 1:
                found.append(_cycle_through(sorted(component), graph))

    for module in sorted(graph):
        if module not in index:
            visit(module)
    return found


def _cycle_through(component: list[str], graph: Graph) -> list[str]:
    """One closed path inside a strongly connected ``component``, starting at its first module."""
    members, path = set(component), [component[0]]
    while True:
        step = min(t for t in graph[path[-1]] if t in members)
        if step in path:
            return [*path[path.index(step) :], step]
        path.append(step)


def problems(graph: Graph | None = None, layers: Sequence[Sequence[str]] = LAYERS) -> list[str]:
    """Every cycle and every import against the layer order, one line each."""
    graph = import_graph() if graph is None else graph
    loops = [f"import cycle: {' -> '.join(cycle)}" for cycle in cycles(graph)]
    return loops + upward_imports(graph, layers)


def layer_line(layers: Sequence[Sequence[str]] = LAYERS) -> str:
    """The order as docs/architecture.md writes it: ``a < b, c < d`` (peers joined by a comma)."""
    return " < ".join(", ".join(f"`{entry}`" for entry in layer) for layer in layers)


def main() -> int:
    found = problems()
    print("\n".join(found) if found else "imports follow the layer order, no cycle")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
