"""Honest outcomes: when no repair can run, ``POST /v1/plans`` answers at once with the final
failed job and its root cause, and the slow system, when it stops without a round, says the
same. One pure decision (``app.pipeline.policy.next_repair``) serves both, so they agree.

Over HTTP: real ``duplex serve`` processes; the one with no slow model runs on a real Redis with
no worker, so anything it enqueued would stay there to be seen. The slow system's stop path runs
``run_slow_job`` on a real database (SQLite, and PostgreSQL where one is given).
"""

from __future__ import annotations

import asyncio
import time
import uuid
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import httpx
import pytest
from conftest import ROOT, emptied_engine
from fakes.fake_llm import FakeLLM, Reply
from support.api import UNREAD_GOAL_EXTRACTION, UNREAD_GOAL_TASK
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    TASK,
    Service,
    attempts,
    redis_url_for_tests,
    running_service,
    service_env,
    start_service,
    task_text,
    wait_final,
)

from app.db import repo
from app.db.enums import JobStatus, System
from app.db.session import make_sessionmaker
from app.outcomes import Extractor, FailureReason, RoundKind
from app.pipeline.evaluate import PlannerBudget, evaluate_extraction
from app.pipeline.observation import Observation, task_source
from app.pipeline.policy import FailedAttempt, NoRepair, Repair, next_repair
from app.pipeline.records import Attempt
from app.pipeline.slow import SlowContext, run_slow_job
from app.pipeline.store import store_attempt
from app.planning.check import check_extraction
from app.planning.domains.library import DomainLibrary
from app.planning.domains.spec import DomainSpec, load_domain_dir
from app.planning.downward.solve import SolverLimits
from app.planning.model.diagnostics import Diagnostic, Severity

NO_GOAL_TASK = ("You have 2 blocks. b1 is on the table. b2 is on top of b1. b2 is clear. "
                "Your arm is empty.")
"""Blocksworld with no goal at all: the rules extractor reads the state and nothing else."""

NO_SLOW_MODEL = "DUPLEX_SLOW_LLM_BASE_URL"
ANSWERED_AT_ONCE_S = 5.0
"""The rules extractor and Level 1 take milliseconds; the bound only absorbs a busy machine."""


@pytest.fixture(scope="module")
def spec() -> DomainSpec:
    return load_domain_dir(ROOT / "domains" / "blocksworld")


# --- the decision itself ---------------------------------------------------------------------


def _failed(spec: DomainSpec, reason: FailureReason, raw: dict[str, Any] | None,
            *extractor_errors: Diagnostic) -> FailedAttempt:
    """An attempt that failed with ``reason`` on ``raw``, as the pipeline records it: Level 1's
    checked extraction and every error diagnostic, the extractor's first."""
    if raw is None:
        return FailedAttempt(reason, errors=extractor_errors)
    checked = check_extraction(spec.model, raw)
    errors = (*extractor_errors,
              *(d for d in checked.diagnostics if d.severity is Severity.ERROR))
    return FailedAttempt(reason, checked.extraction, raw, errors)


def test_without_a_slow_model_only_a_replan_or_a_deterministic_repair_can_run(
        spec: DomainSpec) -> None:
    def decide(failed: FailedAttempt, *, slow: bool = False,
               done: frozenset[RoundKind] = frozenset(), left: int = 4) -> Repair | NoRepair:
        return next_repair(spec.model, failed, done=done, slow_model=slow, rounds_left=left)

    invalid, unsolvable = FailureReason.INVALID_EXTRACTION, FailureReason.UNSOLVABLE
    no_goal = _failed(spec, invalid, {**UNREAD_GOAL_EXTRACTION, "goal": []})
    skipped = decide(no_goal)
    assert isinstance(skipped, NoRepair) and NO_SLOW_MODEL in skipped.why, skipped
    assert "deterministic" in skipped.why
    assert decide(no_goal, slow=True) == Repair(RoundKind.LLM_REPAIR)
    assert isinstance(decide(_failed(spec, unsolvable, MISSING_ARM_EMPTY)), NoRepair)
    assert isinstance(decide(_failed(spec, FailureReason.EXTRACTION_ERROR, None)), NoRepair)
    # A failure the decision has no case for goes to the slow model, or ends the job.
    already = _failed(spec, FailureReason.GOAL_ALREADY_TRUE, UNREAD_GOAL_EXTRACTION)
    assert decide(already, slow=True) == Repair(RoundKind.LLM_REPAIR)
    assert isinstance(decide(already), NoRepair)

    # Level 1 dropped a fact it could not fix and what is left passes it: worth planning.
    glued = {**UNREAD_GOAL_EXTRACTION,
             "init": [*UNREAD_GOAL_EXTRACTION["init"], {"predicate": "glued", "args": ["b1"]}]}
    dropped = _failed(spec, invalid, glued)
    assert dropped.errors, "Level 1 reports the fact it dropped"
    assert decide(dropped) == Repair(RoundKind.DETERMINISTIC_REPAIR)
    assert isinstance(decide(dropped, done=frozenset({RoundKind.DETERMINISTIC_REPAIR})),
                      NoRepair)
    # Not when the extractor erred too: the goal it read in part is another task.
    unread = Diagnostic(1, "unread_goal_sentence", "could not read the goal sentence 'x'")
    assert isinstance(decide(_failed(spec, invalid, glued, unread)), NoRepair)
    # Nor when Level 1 dropped a goal fact: the goal left is another task too.
    half_goal = _failed(spec, invalid, {**UNREAD_GOAL_EXTRACTION, "goal": [
        *UNREAD_GOAL_EXTRACTION["goal"], {"predicate": "glued", "args": ["b3"]}]})
    assert half_goal.errors and half_goal.extraction and half_goal.extraction.goal
    assert isinstance(decide(half_goal), NoRepair)
    # Nor when an error Level 1 cannot drop would recur in the round.
    contradictory = _failed(spec, invalid, {**UNREAD_GOAL_EXTRACTION, "goal": [
        {"predicate": "on", "args": ["b1", "b2"]},
        {"predicate": "on", "args": ["b1", "b2"], "negated": True}]})
    assert isinstance(decide(contradictory), NoRepair)

    # A planner timeout is re-planned with the slow budget, slow model or not; once.
    timeout = _failed(spec, FailureReason.PLANNER_TIMEOUT, MISSING_ARM_EMPTY)
    assert decide(timeout) == Repair(RoundKind.REPLAN)
    assert isinstance(decide(timeout, done=frozenset({RoundKind.REPLAN})), NoRepair)
    # No round left: nothing runs, whatever is configured.
    none_left = decide(_failed(spec, unsolvable, MISSING_ARM_EMPTY), slow=True, left=0)
    assert isinstance(none_left, NoRepair) and "DUPLEX_MAX_REPAIR_ROUNDS" in none_left.why


# --- POST /v1/plans --------------------------------------------------------------------------


def _redis(url: str) -> Any:
    import redis

    return redis.Redis.from_url(url, socket_connect_timeout=1, socket_timeout=2)


def _enqueued(redis_url: str, job_id: str) -> bool:
    """Whether the API put the job in arq's queue (under its id, or the sweeper's id:vN)."""
    client = _redis(redis_url)
    try:
        queued = [m.decode() for m in client.zrange("arq:queue", 0, -1)]
        return any(m.startswith(job_id) for m in queued) or bool(client.keys(f"arq:job:{job_id}*"))
    finally:
        client.close()


@pytest.fixture(scope="module")
def bare(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Service, str]]:
    """No LLM at all (the rules extractor, no slow model), on Redis with no worker."""
    tmp = tmp_path_factory.mktemp("honest")
    for redis_url in redis_url_for_tests(tmp / "redis"):
        env = service_env(mark=f"honest-{uuid.uuid4().hex[:8]}",
                          database_url=f"sqlite+aiosqlite:///{tmp / 'bare.db'}",
                          redis_url=redis_url, slow_url=None, fast_url=None)
        service = start_service(tmp, env, workers=0)
        try:
            yield service, redis_url
        finally:
            service.stop()


def _post(client: httpx.Client, task: str, **extra: Any) -> tuple[httpx.Response, float]:
    started = time.monotonic()
    response = client.post("/v1/plans", json={"domain": "blocksworld", "task": task, **extra})
    return response, time.monotonic() - started


def _tagged(task: str) -> str:
    return f"{task} Request ref r{uuid.uuid4().hex[:10]}."


@pytest.mark.parametrize("task", [NO_GOAL_TASK, UNREAD_GOAL_TASK], ids=["no_goal", "unread_goal"])
def test_no_repair_possible_is_answered_at_once_with_the_root_cause(
        bare: tuple[Service, str], task: str) -> None:
    service, redis_url = bare
    with service.client() as client:
        response, elapsed = _post(client, _tagged(task))
        assert response.status_code == 200, response.text
        job = response.json()
        history = attempts(client, job["id"])
        time.sleep(1.5)  # a sweep or two: a job left to the queue would be picked up by now
        again = client.get(f"/v1/jobs/{job['id']}").json()

    assert elapsed < ANSWERED_AT_ONCE_S, elapsed
    assert job["status"] == "failed" and job["plan"] is None, job
    # The reason is the attempt's own, not "configure a slow model".
    assert job["failure_reason"] == "invalid_extraction", job
    assert job["failure_message"] and job["failure_message"] == history[0]["failure_message"]
    if task == NO_GOAL_TASK:
        assert "the extraction has no goal facts" in job["failure_message"], job
    assert NO_SLOW_MODEL in job["repair_skipped"] and "deterministic" in job["repair_skipped"]
    assert (job["system"], job["rounds_used"], job["attempts"]) == ("fast", 0, 1), job
    assert [(a["system"], a["kind"]) for a in history] == [("fast", "fast")]
    assert response.headers["location"] == f"/v1/jobs/{job['id']}"
    # Final when answered, and nothing went to the slow system afterwards.
    assert {k: again[k] for k in ("status", "version", "failure_reason", "repair_skipped")} == {
        k: job[k] for k in ("status", "version", "failure_reason", "repair_skipped")}
    assert not _enqueued(redis_url, job["id"])


def test_a_planner_timeout_is_still_queued_for_the_replan_without_a_slow_model(
        bare: tuple[Service, str]) -> None:
    service, redis_url = bare
    names = [f"b{i}" for i in range(100)]
    observation = {"objects": [{"name": n} for n in names],
                   "init": [{"predicate": "arm-empty", "args": []}]
                   + [{"predicate": p, "args": [n]} for n in names for p in ("on-table", "clear")]}
    with service.client() as client:
        response, _ = _post(client, "Your goal is to move the blocks. b2 should be on top of b1.",
                            observation=observation, options={"time_limit": 0.2})
        assert response.status_code == 202, response.text
        job = response.json()
        assert job["fast"]["failure_reason"] == "planner_timeout", job["fast"]
        assert job["repair_skipped"] is None
        assert _enqueued(redis_url, job["id"])  # the check above can see an enqueued job
        client.delete(f"/v1/jobs/{job['id']}")


def test_with_a_slow_model_the_same_task_is_queued_and_repaired(
        tmp_path: Path, fake_llm: FakeLLM) -> None:
    fake_llm.set_default(Reply.json({"analysis": "the goal says b1 should be on b2",
                                     "extraction": UNREAD_GOAL_EXTRACTION}))
    with (
        running_service(tmp_path, database="repair.db", mark=f"honest-{uuid.uuid4().hex[:8]}",
                        redis_url=None, slow_url=fake_llm.url, fast_url=None) as service,
        service.client() as client,
    ):
        response, _ = _post(client, _tagged(UNREAD_GOAL_TASK))
        assert response.status_code == 202, response.text
        assert response.json()["status"] in ("queued", "running")
        job = wait_final(client, response.json()["id"])
        history = attempts(client, job["id"])
    assert job["status"] == "succeeded" and job["system"] == "slow", job
    assert job["repair_skipped"] is None and job["rounds_used"] == 1
    assert [a["kind"] for a in history] == ["fast", "llm_repair"]


def test_a_deterministic_repair_is_still_queued_and_run_without_a_slow_model(
        tmp_path: Path, fake_llm: FakeLLM) -> None:
    # Level 1 drops the fact with a predicate the domain lacks; the rest is the whole task.
    fake_llm.set_default(Reply.json({**GOOD_EXTRACTION, "init": [
        *GOOD_EXTRACTION["init"], {"predicate": "glued", "args": ["b1"]}]}))
    with (
        running_service(tmp_path, database="determ.db", mark=f"honest-{uuid.uuid4().hex[:8]}",
                        redis_url=None, slow_url=None, fast_url=fake_llm.url) as service,
        service.client() as client,
    ):
        response, _ = _post(client, task_text(uuid.uuid4().hex[:10]))
        assert response.status_code == 202, response.text
        assert response.json()["fast"]["failure_reason"] == "invalid_extraction"
        job = wait_final(client, response.json()["id"])
        history = attempts(client, job["id"])
    assert job["status"] == "succeeded" and job["system"] == "slow", job
    assert [a["kind"] for a in history] == ["fast", "deterministic_repair"]
    assert job["repair_skipped"] is None and job["rounds_used"] == 1
    assert len(fake_llm.completion_requests) == 1  # the fast extraction, no model after it


# --- the slow system's stop path -------------------------------------------------------------


async def _job_with_fast_attempt(sessions: Any, spec: DomainSpec, attempt: Attempt) -> str:
    """A queued job holding ``attempt`` as its fast attempt, as the API leaves one."""
    async with sessions() as session:
        job = await repo.create_job(session, tenant="t", domain_id=spec.id, task=TASK)
        await store_attempt(session, job_id=job.id, attempt=attempt, parent_revision_id=None)
        await repo.record_progress(session, job_id=job.id, owner=None, rounds_used=0,
                                   system=System.FAST)
        await session.commit()
        return job.id


@pytest.mark.parametrize("fast_failure", ["unsolvable", "planner_timeout"])
async def test_the_slow_system_stops_with_the_root_cause_when_no_repair_can_run(
        migrated_db_url: str, spec: DomainSpec, fast_failure: str) -> None:
    limits = SolverLimits(time_limit_s=20)
    fast = await asyncio.to_thread(
        evaluate_extraction, spec,
        Attempt(system=System.FAST, round=0, kind=RoundKind.FAST, extractor=Extractor.LLM),
        MISSING_ARM_EMPTY, source=task_source(TASK, Observation()),
        budget=PlannerBudget(limits=limits))
    assert fast.failure_reason is FailureReason.UNSOLVABLE
    if fast_failure == "planner_timeout":
        # As stored when the request's short planner budget ran out on this problem.
        fast = replace(fast, failure_reason=FailureReason.PLANNER_TIMEOUT,
                       failure_message="the planner ran out of time")
    engine = await emptied_engine(migrated_db_url)
    sessions = make_sessionmaker(engine)
    try:
        job_id = await _job_with_fast_attempt(sessions, spec, fast)
        ctx = SlowContext(sessions=sessions,
                          library=DomainLibrary(builtin=MappingProxyType({spec.id: spec})),
                          slow_llm=None, planner_slots=asyncio.Semaphore(1), max_rounds=4,
                          planner_limits=limits, lease_s=5.0)
        assert await run_slow_job(ctx, job_id, owner="worker-t") == "failed"
        async with sessions() as session:
            job = await repo.load_job(session, job_id=job_id)
            history = list(await repo.list_attempts(session, job_id))
    finally:
        await engine.dispose()

    assert job is not None and job.status is JobStatus.FAILED
    assert job.repair_skipped is not None and NO_SLOW_MODEL in job.repair_skipped
    if fast_failure == "unsolvable":
        # No round ran: the fast attempt decided the job, and says why.
        assert [a.kind for a in history] == ["fast"]
        assert (job.failure_reason, job.failure_message) == ("unsolvable", fast.failure_message)
        assert (job.system, job.rounds_used) == (System.FAST, 0)
    else:
        # The replan ran (the same problem, planned again on purpose); it decided the job.
        replan = history[-1]
        assert [a.kind for a in history] == ["fast", "replan"]
        assert replan.planner_outcome == "unsolvable" and replan.revision_id == history[0].revision_id
        assert (job.failure_reason, job.failure_message) == ("unsolvable", replan.failure_message)
        assert (job.system, job.rounds_used) == (System.SLOW, 1)
