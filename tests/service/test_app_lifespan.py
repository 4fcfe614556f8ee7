"""The API process's start and stop, run in-process through the app's own lifespan."""

from __future__ import annotations

import gc
from pathlib import Path

from app.config import Settings
from app.db.migrate import upgrade_to_head
from app.main import create_app
from app.planning.domains.library import load_library

DOMAINS = Path(__file__).resolve().parents[2] / "domains"


async def test_the_start_up_heap_is_frozen_while_the_app_serves(tmp_path: Path) -> None:
    url = f"sqlite+aiosqlite:///{tmp_path / 'duplex.db'}"
    await upgrade_to_head(url)
    library = load_library(DOMAINS, validate=False)
    app = create_app(Settings(database_url=url, cache_dir=None), library=library)
    assert gc.get_freeze_count() == 0
    async with app.router.lifespan_context(app):
        # Start-up's objects are out of the collector's full passes while the app serves.
        assert gc.get_freeze_count() > 10_000
        assert app.state.resources.library is library
    # Stopped: handed back, so that a process that builds apps again (tests) frees them.
    assert gc.get_freeze_count() == 0
