"""Planner slots over real HTTP: the wait for one is part of a request's budget, a request that
finds none in time is a 503 with Retry-After and stores nothing, the queue shows on /metrics,
and PDDL is parsed off the event loop, inside the request's time limit.

One real ``duplex serve`` (SQLite, the offline rule extractor) with one planner slot. A hard
floortile problem (no plan within a minute) holds the slot while the others knock. The fast path
with a language model, whose job exists before the planner is waited for, is tested in-process
against the scripted LLM server.
"""

from __future__ import annotations

import asyncio
import re
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import httpx
import pytest
from conftest import BENCH
from fakes.fake_llm import FakeLLM, Reply
from support.api import (
    P02_PROBLEM,
    P02_TASK,
    UNREAD_GOAL_EXTRACTION,
    UNREAD_GOAL_TASK,
    assert_problem,
    serve_sqlite,
    url_client,
)

from app.config import BUILTIN_DOMAINS_DIR
from app.llm.client import LLMClient, LLMConfig
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import FastContext, run_fast
from app.pipeline.records import FailureReason
from app.pipeline.slots import NoPlannerSlotError, PlannerSlots
from app.planning.domains.library import load_library
from app.planning.downward.solve import SolverLimits

# Latency asserted with little slack: run alone, after ./test's parallel part.
pytestmark = pytest.mark.serial

HARD_PROBLEM = (BENCH / "llmp" / "floortile" / "p04.pddl").read_text()
HOLD_S = 12
"""The hard problem's time limit: how long it holds the one planner slot."""
SLACK_S = 3.0
"""What a busy machine adds to a bound measured over HTTP."""
HEALTH_S = 0.5
"""The slowest /healthz may be while a large problem is parsed (its parse takes 1-3 s)."""


@pytest.fixture(scope="module")
def server_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    folder = tmp_path_factory.mktemp("slots")
    env = {"DUPLEX_PLANNER_CONCURRENCY": "1", "DUPLEX_METRICS_PUBLIC": "1",
           "DUPLEX_RATE_LIMIT_PER_MINUTE": "100000"}
    yield from serve_sqlite(folder, env)


@pytest.fixture
def client(server_url: str) -> Iterator[httpx.Client]:
    yield from url_client(server_url)


def _gauge(client: httpx.Client, name: str) -> float:
    found = re.search(rf"^{name} (\S+)$", client.get("/metrics").text, re.MULTILINE)
    assert found is not None, f"no {name} on /metrics"
    return float(found.group(1))


def _until(check: Callable[[], bool], what: str, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < deadline, f"never: {what}"
        time.sleep(0.05)


def _post(url: str, path: str, body: dict[str, Any]) -> tuple[httpx.Response, float]:
    """POST on a client of its own (for another thread); return the response and its time."""
    with httpx.Client(base_url=url, timeout=120.0) as own:
        started = time.monotonic()
        response = own.post(path, json=body)
        return response, time.monotonic() - started


def _job_count(client: httpx.Client) -> int:
    return len(client.get("/v1/jobs", params={"limit": 100}).json()["items"])


def test_a_request_that_finds_no_planner_slot_in_its_budget_is_503_and_stores_nothing(
    client: httpx.Client, server_url: str,
) -> None:
    jobs_before = _job_count(client)
    with ThreadPoolExecutor(max_workers=2) as pool:
        holder = pool.submit(_post, server_url, "/v1/solve", {
            "domain": "floortile", "problem_pddl": HARD_PROBLEM, "time_limit": HOLD_S})
        _until(lambda: _gauge(client, "duplex_planner_slots_busy") == 1, "the slot is held")

        # Waiting counts on /metrics while it lasts.
        waiter = pool.submit(_post, server_url, "/v1/solve", {
            "domain": "blocksworld", "problem_pddl": P02_PROBLEM, "time_limit": 2})
        _until(lambda: _gauge(client, "duplex_planner_queue_length") == 1 or waiter.done(),
               "the second solve waits")
        assert not waiter.done(), "the second solve did not wait for the slot"
        response, elapsed = waiter.result()
        body = assert_problem(response, 503, "planner_busy")
        assert response.headers["retry-after"] == "2"
        assert "2 s" in body["detail"]
        # Bounded by its own budget, not by the holder's (which runs on for seconds).
        assert 2 <= elapsed < 2 + SLACK_S, elapsed
        assert _gauge(client, "duplex_planner_queue_length") == 0

        # The fast path of POST /v1/plans: the same bound, and no job is left behind.
        plan, elapsed = _post(server_url, "/v1/plans", {
            "domain": "blocksworld", "task": P02_TASK, "options": {"time_limit": 1}})
        assert_problem(plan, 503, "planner_busy")
        assert plan.headers["retry-after"] == "1"
        assert 1 <= elapsed < 1 + SLACK_S, elapsed
        assert not holder.done(), "the slot was free before the bound was tested"
        assert _job_count(client) == jobs_before

        held, _ = holder.result()
        assert held.status_code == 200 and held.json()["status"] == "timeout", held.text
    assert "duplex_planner_busy_total" in client.get("/metrics").text
    # The slot is free again: both endpoints plan.
    again = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM})
    assert again.status_code == 200 and again.json()["status"] == "solved", again.text
    planned = client.post("/v1/plans", json={"domain": "blocksworld", "task": P02_TASK})
    assert planned.status_code == 200 and planned.json()["status"] == "succeeded", planned.text
    assert _gauge(client, "duplex_planner_slots_busy") == 0


def _wide_problem(count: int) -> str:
    """A blocksworld problem of ``count`` blocks, about 0.9 MB: its parse takes seconds."""
    blocks = " ".join(f"b{i}" for i in range(count))
    init = " ".join(f"(on-table b{i}) (clear b{i})" for i in range(count))
    return (f"(define (problem wide) (:domain blocksworld) (:objects {blocks})\n"
            f"(:init (arm-empty) {init})\n(:goal (and (on b0 b1))))")


def test_pddl_is_parsed_off_the_event_loop_beside_the_planner(
    client: httpx.Client, server_url: str,
) -> None:
    problem = _wide_problem(23_000)
    assert len(problem) < 1_000_000
    with ThreadPoolExecutor(max_workers=1) as pool:
        solving = pool.submit(_post, server_url, "/v1/solve", {
            "domain": "blocksworld", "problem_pddl": problem, "time_limit": 0.5})
        slowest, polls = _poll_health(client, solving)
        response, elapsed = solving.result()
    assert polls >= 3, "the solve ended too soon to tell"
    assert slowest < HEALTH_S, f"/healthz took {slowest:.2f} s during the parse"
    result = response.json()
    assert response.status_code == 200, response.text
    # The planner ran its 0.5 s while the text was parsed, and the answer waited for the parse.
    assert result["status"] == "timeout", result
    assert 0 < result["planner_time_s"] < elapsed, (result, elapsed)
    assert result.get("plan_words") is None, result  # no plan: nothing to say, above all not "done"


def test_validate_parses_off_the_event_loop(client: httpx.Client, server_url: str) -> None:
    problem = _wide_problem(23_001)
    with ThreadPoolExecutor(max_workers=1) as pool:
        checking = pool.submit(_post, server_url, "/v1/validate", {
            "domain": "blocksworld", "problem_pddl": problem, "plan": ["(pick-up b0)"]})
        slowest, polls = _poll_health(client, checking)
        response, _ = checking.result()
    assert response.status_code == 200, response.text
    assert polls >= 3 and slowest < HEALTH_S, (polls, slowest)


def _poll_health(client: httpx.Client, work: Future[tuple[httpx.Response, float]]
                 ) -> tuple[float, int]:
    """Time /healthz while ``work`` runs, from its start (the upload, then the parse); return the
    slowest answer and how many there were."""
    slowest, polls = 0.0, 0
    while not work.done():
        started = time.monotonic()
        assert client.get("/healthz").status_code == 200
        slowest = max(slowest, time.monotonic() - started)
        polls += 1
        time.sleep(0.05)
    return slowest, polls


# --- in-process: the fast path with a language model -------------------------------------------


async def test_a_fast_path_whose_llm_call_went_out_hands_its_extraction_on_when_no_slot_frees(
    fake_llm: FakeLLM,
) -> None:
    """The job exists once the LLM request is sent, so no 503 can undo it: the extraction is
    checked and mapped but not planned, failed as a planner timeout, which the slow system
    re-plans with its own budget. Without a call out (the rules), nothing exists yet: raise."""
    spec = load_library(BUILTIN_DOMAINS_DIR, cache_dir=None).get("blocksworld")
    assert spec is not None
    fake_llm.queue(Reply.json(UNREAD_GOAL_EXTRACTION))
    slots = PlannerSlots(1)
    budget = PlannerBudget(limits=SolverLimits(time_limit_s=0.5))
    said: list[float] = []
    async with httpx.AsyncClient() as http:
        llm = LLMClient(LLMConfig(base_url=fake_llm.url, model="small", max_retries=0), http)
        await slots.acquire()  # someone else's planner run
        try:
            attempt = await run_fast(FastContext(llm=llm, planner_slots=slots), spec,
                                     UNREAD_GOAL_TASK, budget=budget, bounded_wait=True,
                                     on_waiting=lambda: said.append(time.monotonic()))
            assert said, "the LLM request was not reported sent"
            assert attempt.failure_reason is FailureReason.PLANNER_TIMEOUT
            assert attempt.extraction is not None and attempt.problem_pddl
            assert attempt.solve is None  # never planned
            assert any(d.code == "planner_busy" for d in attempt.diagnostics)
            assert slots.waiting == 0

            said.clear()
            with pytest.raises(NoPlannerSlotError):
                await run_fast(FastContext(llm=None, planner_slots=slots), spec, P02_TASK,
                               budget=budget, bounded_wait=True,
                               on_waiting=lambda: said.append(time.monotonic()))
            assert not said
        finally:
            slots.release()
        # Unbounded (the slow system's way), it waits for the slot however long that takes.
        freed = threading.Event()

        def free() -> None:
            slots.release()
            freed.set()

        await slots.acquire()
        asyncio.get_running_loop().call_later(2.0, free)  # longer than the budget below
        attempt = await run_fast(FastContext(llm=None, planner_slots=slots), spec, P02_TASK,
                                 budget=PlannerBudget(limits=SolverLimits(time_limit_s=1.5)))
        assert freed.is_set() and attempt.succeeded, attempt.failure_message
    assert slots.busy == 0 and slots.waiting == 0


def test_planner_slots_count_waiters_and_holders() -> None:
    async def scenario() -> list[tuple[int, int]]:
        slots = PlannerSlots(1)
        seen: list[tuple[int, int]] = []
        async with slots:
            waiter = asyncio.ensure_future(slots.acquire())
            await asyncio.sleep(0)
            seen.append((slots.busy, slots.waiting))
            waiter.cancel()
            await asyncio.gather(waiter, return_exceptions=True)
            seen.append((slots.busy, slots.waiting))
        seen.append((slots.busy, slots.waiting))
        return seen

    assert asyncio.run(scenario()) == [(1, 1), (1, 0), (0, 0)]


def test_the_service_starts_its_warm_translator_and_shows_it_on_metrics(
    client: httpx.Client,
) -> None:
    # Started with the service, in the background: it is up without any solve asking for it.
    _until(lambda: _gauge(client, "duplex_warm_translator_up") == 1, "the warm translator is up")
    starts = _gauge(client, "duplex_warm_translator_starts")
    fallbacks = _gauge(client, "duplex_warm_translator_fallbacks")
    assert starts >= 1
    solved = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM})
    assert solved.status_code == 200 and solved.json()["status"] == "solved"
    # The solve ran warm: no component fell back to a cold start, no helper was restarted.
    assert _gauge(client, "duplex_warm_translator_fallbacks") == fallbacks
    assert _gauge(client, "duplex_warm_translator_starts") == starts
