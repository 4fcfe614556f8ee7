"""``open_resources``: the one wiring of every process. The queue is given or built, and only a
built one is closed; ``llm=False`` leaves both models out; an API that cannot reach its Redis
does not start."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from app.config import Settings
from app.db.migrate import upgrade_to_head
from app.planning.domains.library import DomainLibrary, load_library
from app.queue import InProcessQueue
from app.resources import Role, open_resources

ROOT = Path(__file__).resolve().parents[2]
DOMAINS = ROOT / "domains"
UNUSED_LLM = "http://127.0.0.1:9/v1"
"""Never called: the tests only look at which clients were built."""


@pytest.fixture(scope="module")
def library() -> DomainLibrary:
    return load_library(DOMAINS, validate=False)


async def _settings(tmp_path: Path, **values: object) -> Settings:
    url = f"sqlite+aiosqlite:///{tmp_path / 'duplex.db'}"
    await upgrade_to_head(url)
    return Settings(database_url=url, cache_dir=None, **values)  # type: ignore[arg-type]


async def test_a_built_queue_is_closed_with_the_resources_and_a_given_one_is_not(
        tmp_path: Path, library: DomainLibrary) -> None:
    settings = await _settings(tmp_path)
    async with open_resources(settings, Role.CLI, library=library) as built:
        assert isinstance(built.queue, InProcessQueue)
        assert await built.queue.ping()
        assert built.instance_id.startswith("cli-")
    assert not await built.queue.ping()

    async def never(job_id: str) -> None:
        raise AssertionError(f"nothing is enqueued here, yet {job_id} ran")

    given = InProcessQueue(never, 1)
    async with open_resources(settings, Role.WORKER, given, library=library) as resources:
        assert resources.queue is given
    assert await given.ping()
    await given.close()


async def test_llm_false_leaves_both_models_out(tmp_path: Path, library: DomainLibrary) -> None:
    settings = await _settings(tmp_path, fast_llm_base_url=UNUSED_LLM,
                               slow_llm_base_url=UNUSED_LLM)
    async with open_resources(settings, Role.BENCH, library=library) as resources:
        assert resources.fast.llm is not None and resources.slow.slow_llm is not None
        # One planner-slot pool for both systems, as in the service.
        assert resources.fast.planner_slots is resources.slow.planner_slots
    async with open_resources(settings, Role.BENCH, llm=False, library=library) as resources:
        assert resources.fast.llm is None and resources.slow.slow_llm is None


async def test_an_api_that_cannot_reach_its_redis_does_not_start(
        tmp_path: Path, library: DomainLibrary) -> None:
    settings = await _settings(tmp_path, redis_url="redis://127.0.0.1:1/0")
    with pytest.raises(RuntimeError, match=re.escape("cannot reach Redis at redis://127.0.0.1:1/0")):
        async with open_resources(settings, Role.API, library=library):
            pytest.fail("the API started without its queue")


def test_the_shared_wiring_imports_nothing_of_the_api() -> None:
    # The API builds on the resources (app.api.state), never the other way round.
    tree = ast.parse((ROOT / "app" / "resources.py").read_text(encoding="utf-8"))
    imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import)
                for alias in node.names}
    imported |= {node.module for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom) and node.module}
    assert not {name for name in imported if name == "app.api" or name.startswith("app.api.")}
