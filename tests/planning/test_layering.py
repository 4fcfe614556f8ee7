"""The planning core stays pure: no web, database, network or queue imports."""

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
