"""The planning core stays pure (no web, database, network or queue imports) and layered; the
whole service (``app/`` and ``workers/``) is layered top-down too, and no modules import each
other (issue 30: the one arrow that ran back up, from the pipeline to ``app.resources``, and the
cycles ``benchmark.chart`` <-> ``report`` and ``llm.errors`` <-> ``records`` are gone)."""

from __future__ import annotations

import ast
from pathlib import Path

FORBIDDEN = {"fastapi", "starlette", "sqlalchemy", "httpx", "arq", "redis", "uvicorn", "asyncio",
             "aiosqlite", "asyncpg", "app.api", "app.db", "app.llm", "app.pipeline", "workers"}
CORE = Path(__file__).resolve().parents[2] / "app" / "planning"


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_planning_core_imports_nothing_forbidden() -> None:
    files = sorted(CORE.rglob("*.py"))
    assert len(files) >= 8
    offenders = {
        f"{path.relative_to(CORE)}: {name}"
        for path in files
        for name in _imports(path)
        if any(name == bad or name.startswith(bad + ".") for bad in FORBIDDEN)
    }
    assert not offenders, offenders


def test_layering_check_detects_a_forbidden_import(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("import httpx\nfrom sqlalchemy.orm import Session\n")
    assert _imports(bad) == {"httpx", "sqlalchemy.orm"}


MAX_LAYERS = 5


def _node(module: str) -> str | None:
    """The direct child of ``app.planning`` that ``module`` lives in (``app.planning.rules.x`` →
    ``rules``), ``""`` for the package face itself, None outside the core."""
    if module == "app.planning":
        return ""
    if not module.startswith("app.planning."):
        return None
    return module.split(".")[2]


def _absolute(rel: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = ["app", "planning", *rel.parent.parts]
    return ".".join([*package[: len(package) - node.level + 1], *filter(None, [node.module])])


def _core_imports(path: Path, rel: Path) -> set[str]:
    """Every ``app.planning...`` module ``path`` imports, relative imports resolved; for a
    ``from app.planning.x import y`` also ``app.planning.x.y`` (it may name a submodule)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = _absolute(rel, node)
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return {n for n in names if _node(n) is not None}


def core_graph(root: Path = CORE) -> dict[str, set[str]]:
    """The import graph among the core's direct children: each subpackage and each top-level
    module is one node; the package's own ``__init__`` (its public face) is none."""
    nodes = {p.name for p in root.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    nodes |= {p.stem for p in root.glob("*.py") if p.name != "__init__.py"}
    graph: dict[str, set[str]] = {n: set() for n in nodes}
    for path in root.rglob("*.py"):
        rel = path.relative_to(root)
        if rel == Path("__init__.py"):
            continue
        source = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        for name in _core_imports(path, rel):
            target = _node(name)
            if target == "":
                graph[source].add("")  # the face: a core module importing it is a cycle
            elif target in nodes and target != source:
                graph[source].add(target)
    return graph


def layers(graph: dict[str, set[str]]) -> dict[str, int]:
    """Each node's layer: 1 for a node that imports no other node, else one more than the
    highest layer it imports. Raises ``ValueError`` naming a cycle when there is one."""
    layer: dict[str, int] = {}
    visiting: list[str] = []

    def visit(node: str) -> int:
        if node in layer:
            return layer[node]
        if node in visiting:
            raise ValueError(" -> ".join([*visiting[visiting.index(node):], node]))
        visiting.append(node)
        layer[node] = 1 + max((visit(dep) for dep in sorted(graph.get(node, ()))), default=0)
        visiting.pop()
        return layer[node]

    for node in sorted(graph):
        visit(node)
    return layer


def test_planning_core_is_layered_without_cycles() -> None:
    graph = core_graph()
    assert {"model", "rules", "check"} <= graph.keys()
    assert not [n for n, deps in graph.items() if "" in deps], "a core module imports app.planning"
    assert graph["model"] == set(), "model (errors, the data types) is the bottom layer"
    found = layers(graph)
    assert max(found.values()) <= MAX_LAYERS, found


def test_layers_detect_a_cycle_and_count_the_longest_chain(tmp_path: Path) -> None:
    assert layers({"a": set(), "b": {"a"}, "c": {"a", "b"}}) == {"a": 1, "b": 2, "c": 3}
    try:
        layers({"a": {"b"}, "b": {"a"}})
    except ValueError as cycle:
        assert str(cycle) == "a -> b -> a"
    else:
        raise AssertionError("a cycle was not found")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "__init__.py").write_text("")
    (tmp_path / "sub" / "x.py").write_text("from app.planning.top import y\n")
    (tmp_path / "sub" / "z.py").write_text("from . import x\nfrom ..top import y\n")
    (tmp_path / "top.py").write_text("from app.planning.sub import x\nimport app.planning.sub.x\n")
    (tmp_path / "low.py").write_text("import app.planning\n")
    assert core_graph(tmp_path) == {"sub": {"top"}, "top": {"sub"}, "low": {""}}


# --- the whole service: app/ and workers/ ---------------------------------------------------

REPO = CORE.parents[1]
SERVICE_LAYERS: tuple[frozenset[str], ...] = tuple(frozenset(layer) for layer in (
    # Leaves: the package's own (empty) face, the closed enums, metrics, logging, the queue's
    # interface, the LLM client, the pure planning core.
    {"app", "app.outcomes", "app.metrics", "app.logging_setup", "app.queue", "app.llm",
     "app.planning"},
    {"app.db"},
    {"app.webhooks"},
    {"app.config"},  # Settings builds the LLM configs, the webhook policy and planner limits
    {"app.pipeline"},
    {"app.resources"},  # the composition root: open_resources wires the layers below
    {"app.api", "app.benchmark", "app.client"},
    {"app.main", "workers"},
    {"app.cli"},
))
"""Each top-level unit of the service (a package of ``app``, a module of it, ``workers``) on its
layer, lowest first: a unit imports only units on lower layers."""


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def service_modules(root: Path = REPO) -> dict[str, Path]:
    """Every module of ``app`` and ``workers`` by its dotted name (a package by its own)."""
    return {_module_name(path, root): path
            for top in ("app", "workers") for path in sorted((root / top).rglob("*.py"))}


def module_imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``path`` (module ``name``) imports anywhere in it: at the
    top, inside a function, or under TYPE_CHECKING; relative imports resolved, and for a
    ``from x import y`` also ``x.y`` where that is a module."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join([*base, *filter(None, [node.module])])
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return {module for module in found if module in known and module != name}


def unit_of(module: str) -> str:
    """The top-level unit a module belongs to: ``app.pipeline.fast`` → ``app.pipeline``."""
    parts = module.split(".")
    return parts[0] if parts[0] == "workers" else ".".join(parts[:2])


def layer_breaches(graph: dict[str, set[str]], layering: tuple[frozenset[str], ...]
                   ) -> list[str]:
    """Each import of ``graph`` (module → modules) that does not go to a lower layer's unit,
    and each unit no layer names."""
    layer_of = {unit: number for number, units in enumerate(layering) for unit in units}
    breaches = sorted({f"{unit_of(m)} has no layer" for m in graph if unit_of(m) not in layer_of})
    for module, targets in sorted(graph.items()):
        source = unit_of(module)
        for target in sorted(targets):
            goal = unit_of(target)
            if source != goal and layer_of.get(source, -1) <= layer_of.get(goal, -1):
                breaches.append(f"{module} -> {target}")
    return breaches


def import_cycles(graph: dict[str, set[str]]) -> list[str]:
    """Each cycle of imports among modules, found from its first module by name."""
    cycles: list[str] = []
    done: set[str] = set()

    def walk(module: str, path: list[str]) -> None:
        for target in sorted(graph.get(module, ())):
            if target in path:
                cycle = [*path[path.index(target):], target]
                cycles.append(" -> ".join(cycle))
            elif target not in done:
                walk(target, [*path, target])
        done.add(module)

    for module in sorted(graph):
        if module not in done:
            walk(module, [module])
    return sorted(set(cycles))


def service_graph() -> dict[str, set[str]]:
    modules = service_modules()
    known = set(modules)
    return {name: module_imports(name, path, known) for name, path in modules.items()}


def test_the_service_is_layered_top_down() -> None:
    graph = service_graph()
    assert {"app.pipeline.submit", "app.resources", "workers.main"} <= graph.keys()
    assert not layer_breaches(graph, SERVICE_LAYERS)


def test_no_modules_of_the_service_import_each_other() -> None:
    assert not import_cycles(service_graph())


def test_the_service_checks_see_a_breach_and_a_cycle(tmp_path: Path) -> None:
    (tmp_path / "app" / "pipeline").mkdir(parents=True)
    (tmp_path / "workers").mkdir()
    for folder in (tmp_path / "app", tmp_path / "app" / "pipeline", tmp_path / "workers"):
        (folder / "__init__.py").write_text("")
    (tmp_path / "app" / "pipeline" / "use.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from app.resources import R\n")
    (tmp_path / "app" / "pipeline" / "a.py").write_text("from . import b\n")
    (tmp_path / "app" / "pipeline" / "b.py").write_text("def f():\n    from app.pipeline import a\n")
    (tmp_path / "app" / "resources.py").write_text("import app.pipeline.a\n")
    modules = service_modules(tmp_path)
    graph = {name: module_imports(name, path, set(modules)) for name, path in modules.items()}
    assert graph["app.pipeline.use"] == {"app.resources"}
    assert layer_breaches(graph, SERVICE_LAYERS) == ["app.pipeline.use -> app.resources"]
    assert import_cycles(graph) == ["app.pipeline.a -> app.pipeline.b -> app.pipeline.a"]
    assert layer_breaches({"app.new.x": set()}, SERVICE_LAYERS) == ["app.new has no layer"]
