"""The package's imports: no cycle, and none against the layer order of docs/architecture.md.

Imports inside functions and under ``if TYPE_CHECKING:`` count.  The layer order
is written once, as the layer table of docs/architecture.md; :func:`layers`
reads it from there.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hipdyn"
ARCHITECTURE = PACKAGE.parent / "docs" / "architecture.md"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set[str]) -> set[str]:
    """hipdyn modules imported anywhere in ``path`` (module level or in functions).

    Imports under ``if TYPE_CHECKING:`` count too: a circle that only a type
    checker follows is still a circle in the design.
    ``from hipdyn.x import y`` counts as importing ``hipdyn.x.y`` when that is a
    module, else ``hipdyn.x``.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = _module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                     for a in node.names]
        else:
            continue
        for name in names:
            # importing hipdyn.a.b runs hipdyn.a/__init__ too; the edge that matters is b
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != here:
                found.add(name)
    return found


def import_graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    modules = set(paths)
    return {name: _imports(path, modules) for name, path in paths.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as a list of modules (first = last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt):], nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_cycle_finder_finds_a_planted_cycle():
    graph = import_graph()
    graph["hipdyn.errors"] = graph["hipdyn.errors"] | {"hipdyn.params"}
    cycle = find_cycle(graph)
    assert cycle is not None and "hipdyn.errors" in cycle and "hipdyn.params" in cycle


@pytest.mark.slow
def test_function_level_imports_are_in_the_graph():
    """simulate.compile_kernels imports the ISO gait inside the function."""
    assert "hipdyn.gait.iso14242" in import_graph()["hipdyn.simulate"]


# ---- layers ------------------------------------------------------------------------------

def layers() -> list[tuple[str, list[str]]]:
    """The layer table of docs/architecture.md: (layer, module paths) from the first layer down.

    A row with a name in its first cell opens a layer; each backticked ``*.py`` or
    ``package/`` in its second cell is a file or a whole package of hipdyn.
    """
    table = ARCHITECTURE.read_text(encoding="utf-8").split("| layer | module |", 1)[1]
    out: list[tuple[str, list[str]]] = []
    for line in table.splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0]:
            out.append((cells[0], []))
        out[-1][1].extend(p for p in re.findall(r"`([^`]+)`", cells[1])
                          if p.endswith((".py", "/")))
    return out


def layer_of(modules) -> dict[str, int]:
    """Each module's layer index (0 = the first row); the most specific table entry wins.

    A package's ``__init__`` that the table does not name takes the first layer of
    its package's modules.  Raises AssertionError naming a module the table does not place.
    """
    entries = [(path, i) for i, (_, paths) in enumerate(layers()) for path in paths]
    out = {}
    for name in modules:
        rel = "/".join(name.split(".")[1:])
        files = {f"{rel}.py", f"{rel}/__init__.py"} if rel else {"__init__.py"}
        hits = [(len(path), i) for path, i in entries
                if path in files or (path.endswith("/") and
                                     f"{rel}/".startswith(path))]
        if not hits and (PACKAGE / rel / "__init__.py").exists():
            hits = [(0, min(i for path, i in entries if path.startswith(f"{rel}/")))]
        assert hits, f"{name}: not in the layer table of docs/architecture.md; add it"
        out[name] = max(hits)[1]
    return out


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every import of a module from a later layer than the importer's, as text."""
    where = layer_of(graph)
    names = [name for name, _ in layers()]
    return [f"{a} ({names[where[a]]}) imports {b} ({names[where[b]]})"
            for a in sorted(graph) for b in sorted(graph[a]) if where[b] > where[a]]


def test_every_module_is_in_the_layer_table():
    layer_of(import_graph())


def test_no_import_runs_against_the_layers():
    found = upward_imports(import_graph())
    assert not found, "imports against the layer order of docs/architecture.md:\n" + \
        "\n".join(found)


def test_the_layer_check_finds_a_planted_upward_import():
    graph = import_graph()
    graph["hipdyn.contact.kernel"] = graph["hipdyn.contact.kernel"] | {"hipdyn.wear.surface"}
    assert upward_imports(graph) == [
        "hipdyn.contact.kernel (contact) imports hipdyn.wear.surface (wear)"]


def test_the_layer_table_names_only_existing_files():
    for _, paths in layers():
        for path in paths:
            assert (PACKAGE / path).exists(), f"docs/architecture.md names hipdyn/{path}"


def test_contact_never_imports_wear():
    graph = import_graph()
    assert not [(a, b) for a in graph for b in graph[a]
                if a.startswith("hipdyn.contact") and b.startswith("hipdyn.wear")]
