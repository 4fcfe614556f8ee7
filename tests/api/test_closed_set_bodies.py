"""Closed sets at the API edge (issue 30, item 3): ``/openapi.json`` lists the values of a job's
status and failure reason and of an attempt's kind and extractor, and the bodies are the bytes
they were before those fields were typed.

``data/closed_set_bodies.json`` holds the bodies as served by the code before the change
(recorded with ``PYTHONPATH=tests python tests/api/test_closed_set_bodies.py``, which writes it
anew): two jobs and their attempts, written as fixed rows, and a ``POST /v1/plans`` answer whose
ids, times and timings are masked.

``data/error_bodies.json`` holds, the same way, the status, the headers that carry meaning and
the body of each refusal the pipeline's error model answers (issue 30, item 1), of a webhook URL
refused (item 6: checked with the app's settings) and of a job's plan in each format (item 4: the
``Accept`` negotiation moved): recorded before one error model replaced five roots.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import re
import sys
import tempfile
from pathlib import Path
from typing import Any

import httpx
from sqlalchemy import text
from sqlalchemy.ext.asyncio import create_async_engine
from sqlalchemy.pool import NullPool
from support.api import P02_PROBLEM, P02_TASK, UNREAD_GOAL_TASK
from support.slow import blocksworld_only

from app.config import AuthMode, Settings
from app.db.enums import JobStatus
from app.db.migrate import upgrade_to_head
from app.main import create_app
from app.outcomes import Extractor, FailureReason, RoundKind
from app.planning.domains.library import load_library

RECORDED = Path(__file__).parent / "data" / "closed_set_bodies.json"
ERRORS_RECORDED = Path(__file__).parent / "data" / "error_bodies.json"
FAILED, SUCCEEDED = "a" * 32, "b" * 32
TENANT = "default"
"""The tenant of a caller under DUPLEX_AUTH=none."""


def _at(minute: int) -> str:
    return f"2026-12-01 10:{minute:02d}:00.000000"


def _row(table: str, **values: Any) -> tuple[str, dict[str, Any]]:
    names = ", ".join(values)
    params = ", ".join(f":{name}" for name in values)
    return f"INSERT INTO {table} ({names}) VALUES ({params})", values


def _json(value: Any) -> str:
    return json.dumps(value)


def _job(job_id: str, minute: int, **values: Any) -> tuple[str, dict[str, Any]]:
    return _row("jobs", id=job_id, tenant=TENANT, domain_id="blocksworld", task="a task",
                options=_json({"wait": 0}), created_at=_at(minute), updated_at=_at(minute + 5),
                started_at=_at(minute), finished_at=_at(minute + 5), **values)


def _attempt(job_id: str, seq: int, **values: Any) -> tuple[str, dict[str, Any]]:
    return _row("attempts", id=f"{job_id[:30]}{seq:02d}", job_id=job_id, seq=seq,
                started_at=_at(seq), finished_at=_at(seq + 1), timings=_json({"extract_s": 0.5}),
                **values)


FIXTURE = [
    _job(FAILED, 1, status="failed", system="slow", failure_reason="rounds_exhausted",
         failure_message="no repair round is left", rounds_used=2),
    _job(SUCCEEDED, 20, status="succeeded", system="fast", plan=_json(["(pick-up b1)"]),
         plan_words=_json(["Pick up b1."]), plan_cost=1.0, planner_config="lama-first",
         corroborated=True, version=3, progress=_json({
             "step": 1, "status": "failed", "at": "2026-12-01T10:30:00+00:00", "replanned": True,
             "attempt": 2, "outcome": "replan_failed", "failure_reason": "unsolvable",
             "failure_message": "no plan from step 1"})),
    _row("problem_revisions", id="r" * 32, job_id=FAILED, seq=1, source="mapper", round=0,
         pddl="(define (problem p) (:domain blocksworld))", sha256=hashlib.sha256(b"p").hexdigest(),
         created_at=_at(2)),
    _attempt(FAILED, 1, system="fast", round=0, kind="fast", extractor="rules",
             outcome="failed", failure_reason="invalid_extraction", failure_message="unknown",
             revision_id="r" * 32),
    _attempt(FAILED, 2, system="slow", round=1, kind="llm_repair", extractor="llm",
             model="large", outcome="failed", failure_reason="slow_llm_error"),
    _attempt(FAILED, 3, system="slow", round=2, kind="deterministic_repair", extractor="repair",
             outcome="failed", failure_reason="no_progress", planner_outcome="unsolvable"),
    _row("llm_calls", id="c" * 32, job_id=FAILED, attempt_id=f"{FAILED[:30]}02", purpose="repair",
         model="large", base_url="http://127.0.0.1:9/v1",
         messages=_json([{"role": "user", "content": "fix it"}]), retries=1, created_at=_at(3)),
    _row("diagnostics", id="d" * 32, job_id=FAILED, attempt_id=f"{FAILED[:30]}01", seq=0,
         level=1, code="unknown_predicate", severity="error", message="no predicate foo",
         subject=_json(["foo"]), created_at=_at(2)),
    _attempt(SUCCEEDED, 1, system="fast", round=0, kind="fast", extractor="llm", model="small",
             outcome="succeeded", plan=_json(["(pick-up b1)"]), planner_outcome="solved"),
    _attempt(SUCCEEDED, 2, system="fast", round=0, kind="execution_replan",
             extractor="observation", outcome="failed", failure_reason="unsolvable"),
]
PATHS = [f"/v1/jobs/{FAILED}", f"/v1/jobs/{FAILED}/attempts", f"/v1/jobs/{SUCCEEDED}",
         f"/v1/jobs/{SUCCEEDED}/attempts", "/v1/jobs"]
PLAN = "POST /v1/plans (masked)"


def _mask(body: str, job_id: str) -> str:
    """A fresh answer without what differs from run to run: ids, times, timings."""
    body = body.replace(job_id, "JOB")
    body = re.sub(r'"\d{4}-\d\d-\d\dT[^"]*"', '"TIME"', body)
    return re.sub(r'"timings":\{[^}]*\}', '"timings":{}', body)


async def _fixture_database(tmp: Path) -> str:
    """A migrated SQLite database holding ``FIXTURE``; its URL."""
    url = f"sqlite+aiosqlite:///{tmp / 'duplex.db'}"
    await upgrade_to_head(url)
    engine = create_async_engine(url, poolclass=NullPool)
    try:
        async with engine.begin() as connection:
            for sql, params in FIXTURE:
                await connection.execute(text(sql), params)
    finally:
        await engine.dispose()
    return url


async def served_bodies(tmp: Path) -> dict[str, str]:
    """Each body of ``PATHS`` over the fixture, and a masked ``POST /v1/plans`` answer."""
    url = await _fixture_database(tmp)
    settings = Settings(database_url=url, cache_dir=None, auth=AuthMode.NONE,
                        allowed_hosts=("duplex",))
    app = create_app(settings, library=load_library(blocksworld_only(tmp), validate=False))
    bodies: dict[str, str] = {}
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app, client=("127.0.0.1", 40000))
        async with httpx.AsyncClient(transport=transport, base_url="http://duplex") as client:
            for path in PATHS:
                response = await client.get(path)
                assert response.status_code == 200, (path, response.text)
                bodies[path] = response.text
            # The rules cannot read this goal and no slow model is configured: failed at once.
            planned = await client.post("/v1/plans", json={"domain": "blocksworld",
                                                           "task": UNREAD_GOAL_TASK})
            assert planned.status_code == 200, planned.text
            bodies[PLAN] = _mask(planned.text, planned.json()["id"])
    return bodies


def _answer(response: httpx.Response, job_id: str | None = None) -> str:
    """Status, the headers a client acts on, and the body (masked when ``job_id`` is given)."""
    heads = [f"{name}: {response.headers[name]}" for name in ("content-type", "retry-after")
             if name in response.headers]
    body = response.text if job_id is None else _mask(response.text, job_id)
    return "\n".join([str(response.status_code), *heads, body])


async def error_bodies(tmp: Path) -> dict[str, str]:
    """Each refusal of the pipeline's use cases and the planner route over the fixture, and a
    real job's plan in each format; ids and times masked."""
    url = await _fixture_database(tmp)
    # One planner slot, which the test holds for the busy answers; a short fast-path planner
    # limit, which a progress report's replan waits for that slot.
    settings = Settings(database_url=url, cache_dir=None, auth=AuthMode.NONE,
                        allowed_hosts=("duplex",), planner_concurrency=1,
                        fast_planner_time_limit_s=0.3)
    app = create_app(settings, library=load_library(blocksworld_only(tmp), validate=False))
    answers: dict[str, str] = {}
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app, client=("127.0.0.1", 40000))
        async with httpx.AsyncClient(transport=transport, base_url="http://duplex") as client:
            plan = {"domain": "blocksworld", "task": UNREAD_GOAL_TASK}
            answers["plans too large"] = _answer(await client.post(
                "/v1/plans", json={**plan, "task": "b1 is on the table. " * 10_001}))
            for name, url in [("address", "http://10.0.0.1/hook"),
                              ("credentials", "https://user:secret@example.com/hook")]:
                # Refused by the webhook policy (the defaults: public addresses, no credentials).
                answers[f"plans webhook {name}"] = _answer(await client.post("/v1/plans", json={
                    **plan, "options": {"webhook_url": url, "wait": 1}}))
            key = {"Idempotency-Key": "error-bodies"}
            first = await client.post("/v1/plans", json=plan, headers=key)
            assert first.status_code == 200, first.text
            answers["plans key reused"] = _answer(await client.post(
                "/v1/plans", json={**plan, "task": UNREAD_GOAL_TASK + " "}, headers=key),
                first.json()["id"])
            solved = await client.post("/v1/plans", json={
                "domain": "blocksworld", "task": P02_TASK, "options": {"time_limit": 20}})
            assert solved.status_code == 200 and solved.json()["status"] == "succeeded", solved.text
            job = solved.json()["id"]
            for name, params, accept in [("json", {}, None), ("pddl", {"format": "pddl"}, None),
                                         ("bt", {"format": "bt", "checks": "true"}, None),
                                         ("accept text", {}, "text/x-pddl;q=0.9, */*;q=0.1"),
                                         ("not acceptable", {}, "image/png"),
                                         ("unknown format", {"format": "svg"}, None)]:
                answers[f"plan {name}"] = _answer(await client.get(
                    f"/v1/jobs/{job}/plan", params=params,
                    headers={"Accept": accept} if accept else {}), job)
            for name, failed in [("failed", FAILED), ("no problem", SUCCEEDED)]:
                answers[f"plan {name}"] = _answer(await client.get(f"/v1/jobs/{failed}/plan"))
                answers[f"progress {name}"] = _answer(await client.post(
                    f"/v1/jobs/{failed}/progress", json={"step": 1, "status": "done"}))
            for name, report in [("step", {"step": 99, "status": "done"}),
                                 ("text", {"step": 1, "status": "done", "observation": "b1 up"}),
                                 ("fact", {"step": 1, "status": "done", "observation": {
                                     "init": [{"predicate": "flying", "args": ["b1"]}]}})]:
                answers[f"progress invalid {name}"] = _answer(await client.post(
                    f"/v1/jobs/{job}/progress", json=report), job)
            slots = app.state.resources.fast.planner_slots
            await slots.acquire()
            try:
                answers["plans busy"] = _answer(await client.post("/v1/plans", json={
                    "domain": "blocksworld", "task": P02_TASK, "options": {"time_limit": 0.2}}))
                answers["solve busy"] = _answer(await client.post("/v1/solve", json={
                    "domain": "blocksworld", "problem_pddl": P02_PROBLEM, "time_limit": 0.2}))
                answers["progress busy"] = _answer(await client.post(
                    f"/v1/jobs/{job}/progress", json={"step": 1, "status": "failed"}), job)
            finally:
                slots.release()
            metrics = (await client.get("/metrics")).text
            answers["busy counted"] = "\n".join(
                line for line in metrics.splitlines() if "duplex_planner_busy_total" in line)
    return answers


def test_error_bodies_are_the_bytes_recorded_before_one_error_model(tmp_path: Path) -> None:
    recorded = json.loads(ERRORS_RECORDED.read_text())
    served = asyncio.run(error_bodies(tmp_path))
    assert list(served) == list(recorded)
    for name, answer in served.items():
        assert answer == recorded[name], name
    # Each kind of refusal is reached: the comparison covers every mapping.
    statuses = {name: answer.split("\n", 1)[0] for name, answer in served.items()}
    assert [statuses[f"{path} busy"] for path in ("plans", "solve", "progress")] == ["503"] * 3
    assert (statuses["plans too large"], statuses["plans key reused"], statuses["plan failed"],
            statuses["progress no problem"], statuses["progress invalid step"],
            statuses["plan not acceptable"], statuses["plan json"]) == (
        "413", "422", "409", "409", "422", "406", "200")


def test_bodies_are_the_bytes_recorded_before_the_fields_were_typed(tmp_path: Path) -> None:
    recorded = json.loads(RECORDED.read_text())
    served = asyncio.run(served_bodies(tmp_path))
    assert list(served) == list(recorded)
    for name, body in served.items():
        assert body == recorded[name], name
    # The fixture reaches every typed field with a value, so the comparison covers them.
    failed = json.loads(served[f"/v1/jobs/{FAILED}/attempts"])["items"]
    assert [(a["kind"], a["extractor"], a["failure_reason"]) for a in failed] == [
        ("fast", "rules", "invalid_extraction"), ("llm_repair", "llm", "slow_llm_error"),
        ("deterministic_repair", "repair", "no_progress")]
    plan = json.loads(served[PLAN])
    assert (plan["status"], plan["extractor"], plan["fast"]["failure_reason"]) == (
        "failed", "rules", plan["failure_reason"]) and plan["failure_reason"]


def test_openapi_lists_the_closed_sets() -> None:
    schemas = create_app(Settings(cache_dir=None)).openapi()["components"]["schemas"]

    def values(model: str, field: str) -> list[str]:
        """The enum a field's schema names, directly, through a $ref, or beside null."""
        schema = schemas[model]["properties"][field]
        for option in [schema, *schema.get("anyOf", [])]:
            if "$ref" in option:
                option = schemas[option["$ref"].rsplit("/", 1)[-1]]
            if "enum" in option:
                return list(option["enum"])
        raise AssertionError(f"{model}.{field} lists no values: {schema}")

    def listed(enum: type[JobStatus | FailureReason | RoundKind | Extractor]) -> list[str]:
        return [member.value for member in enum]

    assert values("JobOut", "status") == listed(JobStatus)
    for model, field, enum in [
            ("JobOut", "failure_reason", FailureReason), ("PlanOut", "failure_reason", FailureReason),
            ("FastOut", "failure_reason", FailureReason), ("PlanOut", "extractor", Extractor),
            ("AttemptOut", "kind", RoundKind), ("AttemptOut", "extractor", Extractor),
            ("AttemptOut", "failure_reason", FailureReason)]:
        assert values(model, field) == listed(enum), (model, field)


if __name__ == "__main__":
    # Record the bodies as this checkout serves them (the code before a change to compare).
    for path, serve in [(RECORDED, served_bodies), (ERRORS_RECORDED, error_bodies)]:
        with tempfile.TemporaryDirectory() as folder:
            path.parent.mkdir(exist_ok=True)
            path.write_text(json.dumps(asyncio.run(serve(Path(folder))), indent=1) + "\n")
        print(f"wrote {path}", file=sys.stderr)
