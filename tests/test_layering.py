"""The planning core stays pure: no web, database, network or queue imports."""

from __future__ import annotations

import ast
from pathlib import Path

FORBIDDEN = {"fastapi", "starlette", "sqlalchemy", "httpx", "arq", "redis", "uvicorn", "asyncio",
             "aiosqlite", "asyncpg", "app.api", "app.db", "app.llm", "app.pipeline", "workers"}
CORE = Path(__file__).resolve().parents[1] / "app" / "planning"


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
