"""The import graph of mirrorsim's own code: no cycle, and no engine module importing a plug-in.

Every module of ``mirrorsim`` (and of the built-in plug-ins, ``plugins/``, installed as
``_mirrorsim_plugins``, and of the launchers in ``hydra_plugins/mirrorsim_launcher``) is parsed
with :mod:`ast`; every import counts, a function's own as much as a module's (an import moved into
a function still runs, and still needs the module it names). A cycle is named module by module.

``from a import b`` is an edge to ``a.b`` where that is a module, else to ``a`` (``b`` is then
a name ``a`` defines). The packages above an imported module are not edges of their own: they are
imported first, but only for their ``__init__``, which names its own imports.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Folder -> the package it installs as (pyproject.toml's [tool.setuptools.package-dir]).
PACKAGES = {
    "mirrorsim": "mirrorsim",
    "plugins": "_mirrorsim_plugins",
    "hydra_plugins/mirrorsim_launcher": "hydra_plugins.mirrorsim_launcher",
}
ENGINE = "mirrorsim"
BUILTIN_PLUGINS = "_mirrorsim_plugins"


def _module_files() -> dict[str, Path]:
    modules = {}
    for folder, package in PACKAGES.items():
        base = ROOT / folder
        for path in sorted(base.rglob("*.py")):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join([package, *parts])] = path
    return modules


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The modules of ``known`` that module ``name`` (the file ``path``) imports, anywhere in it."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if _is_package(path) else name.rpartition(".")[0]
    found: set[str] = set()

    def owner(target: str) -> str | None:
        """``target`` or the nearest package above it that is one of ``known``."""
        while target:
            if target in known:
                return target
            target = target.rpartition(".")[0]
        return None

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                hit = owner(alias.name)
                if hit:
                    found.add(hit)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                hit = sub if sub in known else owner(source)
                if hit:
                    found.add(hit)
    found.discard(name)
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of mirrorsim's own code it imports."""
    files = _module_files()
    known = set(files)
    return {name: _imports(name, path, known) for name, path in files.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The graph's cycles: each strongly connected component of more than one module (Tarjan),
    as one cycle through it (a path that starts and ends at its first module, sorted)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []
    counter = 0

    def connect(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(component)

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return [_cycle_through(graph, c) for c in sorted(components, key=sorted)]


def _cycle_through(graph: dict[str, set[str]], component: set[str]) -> list[str]:
    """A shortest cycle from the component's first module back to it (breadth first)."""
    start = min(component)
    previous: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & component):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(previous[path[-1]])
                    return [*reversed(path), start]
                if w not in previous:
                    previous[w] = v
                    nxt.append(w)
        frontier = nxt
    return sorted(component)  # not reached: every module of a component leads back


def _component_of(graph: dict[str, set[str]], module: str) -> frozenset[str]:
    """Every module that ``module`` reaches and that reaches it back."""

    def reach(start: str, edges) -> set[str]:
        seen, todo = {start}, [start]
        while todo:
            for w in edges(todo.pop()):
                if w not in seen:
                    seen.add(w)
                    todo.append(w)
        return seen

    forward = reach(module, lambda v: graph.get(v, ()))
    backward = reach(module, lambda v: [u for u, ws in graph.items() if v in ws])
    return frozenset(forward & backward)


def _described(graph: dict[str, set[str]]) -> list[tuple[frozenset[str], str]]:
    out = []
    for cycle in cycles(graph):
        members = _component_of(graph, cycle[0])
        rest = sorted(members - set(cycle))
        also = f" (the knot also holds {', '.join(rest)})" if rest else ""
        out.append((members, " -> ".join(cycle) + also))
    return out


def test_the_graph_sees_function_level_and_relative_imports():
    graph = import_graph()
    assert "mirrorsim.application.execute" in graph and "_mirrorsim_plugins.humanoid.world" in graph
    # a function's own import counts (mirrorsim.__init__ imports mirrorsim.application.execute
    # inside run())
    assert "mirrorsim.application.execute" in graph["mirrorsim"]
    # a relative import resolves (the humanoid package's "from .world import HumanoidWorld")
    assert "_mirrorsim_plugins.humanoid.world" in graph["_mirrorsim_plugins.humanoid"]


def test_cycles_are_found_and_named():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    graph = import_graph()
    found = [text for _, text in _described(graph)]
    assert not found, "import cycles:\n" + "\n".join(found)


def _engine_imports_of_plugins() -> set[tuple[str, str]]:
    return {
        (module, target)
        for module, targets in import_graph().items()
        if module == ENGINE or module.startswith(f"{ENGINE}.")
        for target in targets
        if target == BUILTIN_PLUGINS or target.startswith(f"{BUILTIN_PLUGINS}.")
    }


def test_the_engine_imports_no_plugin():
    """Engine modules never import a plug-in (a plug-in may import the engine): what the engine
    needs of a world comes through the registry and the world's declared interface."""
    bad = sorted(_engine_imports_of_plugins())
    assert not bad, "\n".join(f"{module} imports {target}" for module, target in bad)
