"""Plain SQL on a test database, past the ORM (no tests here)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import text
from sqlalchemy.ext.asyncio import AsyncEngine


async def run_sql(engine: AsyncEngine, *statements: tuple[str, dict[str, Any]]) -> list[Any]:
    """Run statements in one transaction on ``engine``, then dispose of it; return the last
    statement's rows, if any."""
    try:
        async with engine.begin() as connection:
            rows: list[Any] = []
            for sql, params in statements:
                result = await connection.execute(text(sql), params)
                rows = list(result) if result.returns_rows else []
            return rows
    finally:
        await engine.dispose()
