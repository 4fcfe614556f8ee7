"""A webhook URL is checked at submission under the app's own settings (``Settings`` given to
``create_app``), not under a second ``Settings()`` read from the environment (issue 30, item 6)."""

from __future__ import annotations

import asyncio
from pathlib import Path

import httpx
from support.api import UNREAD_GOAL_TASK
from support.slow import blocksworld_only

from app.config import AuthMode, Settings
from app.main import create_app
from app.planning.domains.library import load_library

PRIVATE_HOOK = "http://10.0.0.1/hook"


async def _status_of_a_private_hook(tmp: Path, *, allow_private: bool) -> tuple[int, str]:
    settings = Settings(database_url=f"sqlite+aiosqlite:///{tmp / 'duplex.db'}", cache_dir=None,
                        auth=AuthMode.NONE, allowed_hosts=("duplex",),
                        webhook_allow_private=allow_private)
    app = create_app(settings, library=load_library(blocksworld_only(tmp), validate=False))
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app, client=("127.0.0.1", 40000))
        async with httpx.AsyncClient(transport=transport, base_url="http://duplex") as client:
            response = await client.post("/v1/plans", json={
                "domain": "blocksworld", "task": UNREAD_GOAL_TASK,
                "options": {"webhook_url": PRIVATE_HOOK}})
    return response.status_code, response.text


def test_the_apps_settings_decide_a_webhook_address(tmp_path: Path) -> None:
    opened, _body = asyncio.run(_status_of_a_private_hook(tmp_path / "open", allow_private=True))
    assert opened == 200
    refused, body = asyncio.run(_status_of_a_private_hook(tmp_path / "strict", allow_private=False))
    assert refused == 422 and "10.0.0.1 is private" in body
