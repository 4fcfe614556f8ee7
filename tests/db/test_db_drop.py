"""The database connection dropped in the middle of a slow-system job (PostgreSQL): after the
connections come back the job ends in a final state, with no duplicated or half-written rows."""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from conftest import POSTGRES_URL, ROOT, fresh_postgres_database, start_server
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    attempts,
    blocksworld_only,
    repair_answer,
    task_text,
    wait_final,
)

pytestmark = pytest.mark.skipif(not POSTGRES_URL, reason=(
    "needs PostgreSQL (DUPLEX_TEST_POSTGRES_URL; ./test starts one)"))

SLOW_ANSWER_DELAY_S = 3.0


def terminate_connections(database_url: str) -> int:
    """Kill every server-side connection to the database, as a database restart would."""
    import asyncpg

    name = database_url.rsplit("/", 1)[1]
    admin = (POSTGRES_URL or "").replace("postgresql+asyncpg://", "postgresql://")

    async def run() -> int:
        conn = await asyncpg.connect(admin)
        try:
            rows = await conn.fetch(
                "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                "WHERE datname = $1 AND pid <> pg_backend_pid()", name)
            return len(rows)
        finally:
            await conn.close()

    return asyncio.run(run())


@pytest.fixture
def database_url() -> str:
    url = fresh_postgres_database()
    subprocess.run([sys.executable, "-m", "app.cli", "migrate"], cwd=ROOT, check=True,
                   env={**os.environ, "DATABASE_URL": url}, capture_output=True)
    return url


@pytest.fixture
def fake() -> Iterator[FakeLLM]:
    with FakeLLM() as llm:
        # The fast extraction misses (arm-empty); the repair answers slowly, so the
        # connections can be cut while the round is under way.
        llm.set_default(Reply.json(MISSING_ARM_EMPTY))
        llm.when("Diagnostics:", Reply.json(repair_answer(GOOD_EXTRACTION),
                                            delay_s=SLOW_ANSWER_DELAY_S))
        yield llm


def test_a_job_survives_its_database_connections_being_cut(
    tmp_path: Path, database_url: str, fake: FakeLLM
) -> None:
    env = {
        "DUPLEX_DOMAINS_DIR": str(blocksworld_only(tmp_path)),
        "DUPLEX_FAST_LLM_BASE_URL": fake.url,
        "DUPLEX_SLOW_LLM_BASE_URL": fake.url,
        "DUPLEX_JOB_LEASE_S": "3",
        "DUPLEX_SWEEP_INTERVAL_S": "1",
        "DUPLEX_LLM_MAX_RETRIES": "0",
    }
    server = start_server(tmp_path, database_url=database_url, env=env)
    try:
        with httpx.Client(base_url=server.url, timeout=30) as client:
            response = client.post("/v1/plans", json={"domain": "blocksworld",
                                                      "task": task_text("dbdrop")})
            assert response.status_code == 202, response.text
            job_id = response.json()["id"]
            # Wait until the slow round has asked the model, then cut every connection.
            deadline = time.monotonic() + 20
            while not any("Diagnostics:" in (r.last_user_message or "") for r in fake.requests):
                assert time.monotonic() < deadline, "the slow round never started"
                time.sleep(0.05)
            assert terminate_connections(database_url) >= 1
            final = wait_final(client, job_id, seconds=60)
            assert final["status"] == "succeeded", final
            assert final["system"] == "slow"
            items = attempts(client, job_id)
            seqs = [a["seq"] for a in items]
            assert seqs == list(range(1, len(seqs) + 1)), seqs
            assert items[0]["kind"] == "fast"
            assert all(a["outcome"] in ("succeeded", "failed") for a in items)
            assert items[-1]["outcome"] == "succeeded"
            revisions = [a["revision"]["seq"] for a in items if a["revision"]]
            assert len(set(revisions)) == 2, revisions
            assert client.get("/healthz").status_code == 200
    finally:
        server.stop()
