"""Graceful shutdown of ``duplex serve`` (embedded mode): an in-flight request finishes, the
in-process worker hands its job back, and the next start resumes and completes it."""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path

import httpx
from conftest import BENCH, start_server
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    attempts,
    blocksworld_only,
    db_rows,
    repair_answer,
    task_text,
    wait_final,
)

SLOW_ANSWER_DELAY_S = 4.0


def test_sigterm_finishes_requests_and_the_job_resumes_after_restart(tmp_path: Path) -> None:
    database_url = f"sqlite+aiosqlite:///{tmp_path / 'duplex.db'}"
    with FakeLLM() as fake:
        fake.set_default(Reply.json(MISSING_ARM_EMPTY))
        fake.when("Diagnostics:", Reply.json(repair_answer(GOOD_EXTRACTION),
                                             delay_s=SLOW_ANSWER_DELAY_S))
        env = {"DUPLEX_DOMAINS_DIR": str(blocksworld_only(tmp_path)),
               "DUPLEX_FAST_LLM_BASE_URL": fake.url, "DUPLEX_SLOW_LLM_BASE_URL": fake.url,
               "DUPLEX_LLM_MAX_RETRIES": "0", "DUPLEX_JOB_LEASE_S": "60"}
        server = start_server(tmp_path, database_url=database_url, env=env)
        try:
            with httpx.Client(base_url=server.url, timeout=60) as client:
                job_id = client.post("/v1/plans", json={"domain": "blocksworld",
                                                        "task": task_text("shutdown")}
                                     ).json()["id"]
                deadline = time.monotonic() + 20
                while not any("Diagnostics:" in (r.last_user_message or "")
                              for r in fake.requests):
                    assert time.monotonic() < deadline, "the slow round never started"
                    time.sleep(0.05)
                # A planner request in flight when the signal arrives must still be answered.
                problem = (BENCH / "llmp" / "blocksworld" / "p04.pddl").read_text()
                answer: dict[str, object] = {}

                def solve() -> None:
                    answer["response"] = client.post(
                        "/v1/solve", json={"domain": "blocksworld", "problem_pddl": problem})

                solver = threading.Thread(target=solve)
                solver.start()
                time.sleep(0.2)
                server.process.send_signal(signal.SIGTERM)
                solver.join(timeout=40)
                # uvicorn re-raises the signal once its graceful shutdown is complete.
                assert server.process.wait(timeout=40) in (0, -signal.SIGTERM)
                assert "Application shutdown complete" in server.log.read_text()
            response = answer["response"]
            assert isinstance(response, httpx.Response) and response.status_code == 200
            assert response.json()["status"] == "solved"
        finally:
            server.stop()

        # The job was handed back, not left running under a dead process's lease.
        assert db_rows(tmp_path / "duplex.db", "SELECT status, lease_owner FROM jobs WHERE id = ?",
                       job_id) == [("queued", None)]
        restarted = start_server(tmp_path, database_url=database_url, env=env)
        try:
            with httpx.Client(base_url=restarted.url, timeout=60) as client:
                final = wait_final(client, job_id, seconds=60)
                assert final["status"] == "succeeded", final
                items = attempts(client, job_id)
                assert [a["seq"] for a in items] == list(range(1, len(items) + 1))
                assert [a["kind"] for a in items] == ["fast", "llm_repair"]
        finally:
            restarted.stop()
