"""The bounded fast path: ``POST /v1/plans`` waits on the fast model for at most the fast budget
(``DUPLEX_FAST_BUDGET_S``), a timed-out call is not retried inside the request, every call sends
a ``max_tokens`` bound, and the fast path's job lease outlives its budget, so a job is worked by
one system at a time.

Over real HTTP: ``duplex serve`` (embedded worker, SQLite) with the scripted fake
(tests/fakes/fake_llm.py) as the fast model, which stalls, and as the slow model, which answers.
"""

from __future__ import annotations

import json
import threading
import time
import uuid
from datetime import datetime
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import BENCH
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    attempts,
    db_rows,
    post_plan,
    repair_answer,
    running_service,
    task_text,
    wait_final,
    wait_for,
)
from test_fast_llm import SUITES, answer_for

from app.benchmark.suite import load_suite
from app.config import BUILTIN_DOMAINS_DIR, FAST_LEASE_MARGIN_S, Settings
from app.llm.tokens import COMPLETION_BASE_TOKENS, completion_token_bound, estimate_tokens
from app.pipeline.observation import read_observation
from app.planning import SolverLimits
from app.planning.domains.library import load_library
from app.planning.domains.schema import extraction_schema

STALL_S = 30.0
"""Far past every timeout here: the fast model never answers in time."""


def _marker() -> str:
    return f"T{uuid.uuid4().hex[:10]}"


class Arrivals:
    """A fake's answer that notes when each request arrived (monotonic seconds)."""

    def __init__(self, reply: Reply) -> None:
        self._reply = reply
        self._lock = threading.Lock()
        self.times: list[float] = []

    def __call__(self, request: dict[str, Any]) -> Reply:
        with self._lock:
            self.times.append(time.monotonic())
        return self._reply


# --- settings ----------------------------------------------------------------------------------


def test_the_fast_model_is_bounded_by_the_fast_budget_and_the_slow_one_is_not(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("DUPLEX_FAST_LLM_BASE_URL", "http://fast/v1")
    monkeypatch.setenv("DUPLEX_SLOW_LLM_BASE_URL", "http://slow/v1")
    defaults = Settings()
    assert defaults.fast_budget_s == 60.0 and defaults.llm_max_tokens == 8192
    monkeypatch.setenv("DUPLEX_FAST_BUDGET_S", "7.5")
    monkeypatch.setenv("DUPLEX_LLM_MAX_TOKENS", "2048")
    settings = Settings()
    fast, slow = settings.fast_llm(), settings.slow_llm()
    assert fast is not None and slow is not None
    assert (fast.budget_s, fast.retry_timeouts, fast.max_tokens) == (7.5, False, 2048)
    # The slow system has no request waiting on it: its calls retry timeouts as before.
    assert (slow.budget_s, slow.retry_timeouts, slow.max_tokens) == (None, True, 2048)


@pytest.mark.parametrize("budget_s", [1.0, 60.0, 600.0])
@pytest.mark.parametrize("time_limit", [None, 0.5, 25.0, 600.0])
def test_the_fast_lease_outlives_the_fast_budget_and_the_planner_limit(
    budget_s: float, time_limit: float | None,
) -> None:
    settings = Settings(fast_budget_s=budget_s)
    planner_limit = settings.fast_planner_limit_s(time_limit)
    assert planner_limit == min(time_limit or settings.fast_planner_time_limit_s,
                                settings.max_request_planner_time_limit_s)
    lease = settings.fast_lease_s(planner_limit)
    # Derived from the fast budget, not from the planner limit alone (it was limit * 3 + 60).
    assert lease == budget_s + planner_limit + FAST_LEASE_MARGIN_S
    assert lease > budget_s + planner_limit


def test_planner_limits_come_from_the_settings_in_one_place() -> None:
    settings = Settings(fast_planner_time_limit_s=10, max_request_planner_time_limit_s=30,
                        slow_planner_time_limit_s=500, planner_memory_limit_mb=512)
    # A request's limit is its own, capped; a replan or a solve without one gets the default.
    assert settings.fast_limits(50) == SolverLimits(time_limit_s=30, memory_limit_mb=512)
    assert settings.fast_limits(2.5) == SolverLimits(time_limit_s=2.5, memory_limit_mb=512)
    assert settings.fast_limits() == SolverLimits(time_limit_s=10, memory_limit_mb=512)
    assert settings.slow_limits() == SolverLimits(time_limit_s=500, memory_limit_mb=512)


# --- max_tokens covers what a right answer needs ---------------------------------------------


@pytest.mark.skipif(not BENCH.is_dir(), reason="the shared bench data is not here")
def test_the_max_tokens_bound_leaves_room_for_every_ground_truth_answer() -> None:
    """Every shared task's right answer (its ground truth less what the observation states),
    written as indented JSON (the wordiest way a model answers), fits the bound the fast
    extractor sends for that task."""
    library = load_library(BUILTIN_DOMAINS_DIR, validate=False)
    checked = 0
    for folder, domain, _ in SUITES:
        spec = library.get(domain)
        assert spec is not None, domain
        suite = load_suite(BENCH / folder)
        for task in suite.tasks:
            needed = estimate_tokens(json.dumps(answer_for(spec, suite, task), indent=2))
            text = read_observation(spec, task.observation).text or ""
            bound = completion_token_bound(extraction_schema(spec.model),
                                           len(task.text) + len(text))
            assert needed <= bound, (folder, task.id, needed, bound)
            checked += 1
    assert checked >= 80, checked  # every task of the twelve suites


# --- over HTTP: a stalled fast model ------------------------------------------------------------


def test_a_stalled_model_gets_the_request_answered_202_within_12_s(tmp_path: Path) -> None:
    """The issue's case: DUPLEX_LLM_TIMEOUT_S=5 with retries allowed. The timed-out call is not
    tried again; the job goes to the slow system, which answers and succeeds."""
    marker = _marker()
    with FakeLLM() as fast, FakeLLM() as slow:
        fast.set_default(Reply.json(GOOD_EXTRACTION, delay_s=STALL_S))
        slow.set_default(Reply.json(repair_answer(GOOD_EXTRACTION)))
        with running_service(
            tmp_path, database="stalled.db", mark=marker, redis_url=None, slow_url=slow.url,
            fast_url=fast.url, DUPLEX_LLM_TIMEOUT_S="5", DUPLEX_LLM_MAX_RETRIES="3",
        ) as service, service.client() as client:
            started = time.monotonic()
            response = post_plan(client, marker)
            elapsed = time.monotonic() - started
            body = response.json()
            job = wait_final(client, body["id"])
            history = attempts(client, body["id"])

    assert response.status_code == 202, response.text
    assert 5.0 <= elapsed < 12.0, elapsed
    assert body["fast"]["failure_reason"] == "llm_timeout", body["fast"]
    assert "timeout after 5 s" in body["fast"]["failure_message"], body["fast"]
    # The try's own timeout ran out, well inside the 60 s budget: that is the setting to raise.
    assert "raise DUPLEX_LLM_TIMEOUT_S" in body["fast"]["failure_message"], body["fast"]
    (extract_request,) = fast.completion_requests  # one try: the timeout was not repeated
    sent = extract_request.body or {}
    schema = sent["response_format"]["json_schema"]["schema"]
    assert sent["max_tokens"] == completion_token_bound(schema, len(task_text(marker)))
    assert sent["max_tokens"] >= COMPLETION_BASE_TOKENS
    assert job["status"] == "succeeded" and job["system"] == "slow", job
    assert [(a["system"], a["kind"]) for a in history] == [("fast", "fast"),
                                                            ("slow", "llm_repair")]
    assert history[0]["llm_calls"][0]["retries"] == 0


def _lease_s(database: Path, marker: str) -> float | None:
    rows = db_rows(database, "SELECT created_at, lease_expires_at FROM jobs WHERE task LIKE ?",
                   f"%{marker}%")
    if not rows or rows[0][1] is None:
        return None
    created, expires = (datetime.fromisoformat(str(value)) for value in rows[0])
    return (expires - created).total_seconds()


def test_with_a_short_lease_a_stalled_job_is_worked_by_one_system_at_a_time(
    tmp_path: Path,
) -> None:
    """The slow system's lease is 1 s and the sweeper looks every second; the fast model stalls
    far past the fast budget (3 s, shorter than the 30 s timeout). The fast path gives up at its
    budget, under a lease that outlives it; only then does the slow system take the job. Its
    attempts are stored once each, in order, the fast one first."""
    marker = _marker()
    # The lease the fast path held before was planner_s * 3 + 60 (63 s): a second short.
    budget_s, planner_s = 3.0, 1.0
    stalled = Arrivals(Reply.json(GOOD_EXTRACTION, delay_s=STALL_S))
    repaired = Arrivals(Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=0.2))
    with FakeLLM() as fast, FakeLLM() as slow:
        fast.set_default(stalled)
        slow.set_default(repaired)
        with running_service(
            tmp_path, database="lease.db", mark=marker, redis_url=None, slow_url=slow.url,
            fast_url=fast.url, DUPLEX_JOB_LEASE_S="1", DUPLEX_SWEEP_INTERVAL_S="1",
            DUPLEX_FAST_BUDGET_S=str(budget_s), DUPLEX_LLM_TIMEOUT_S="30",
            DUPLEX_LLM_MAX_RETRIES="3", DUPLEX_FAST_PLANNER_TIME_LIMIT_S=str(planner_s),
        ) as service, service.client() as client:
            answered: dict[str, Any] = {}

            def plan() -> None:
                with service.client() as own:
                    started = time.monotonic()
                    answered["response"] = post_plan(own, marker)
                    answered["elapsed"] = time.monotonic() - started

            posting = threading.Thread(target=plan)
            posting.start()
            try:
                # While the fast model stalls, the fast path holds the job for longer than it
                # can take.
                lease = wait_for(lambda: _lease_s(service.database_path, marker), 10,
                                 "the fast path took no lease")
            finally:
                posting.join(30)
            assert not posting.is_alive(), "POST /v1/plans still waits on the stalled model"
            response: httpx.Response = answered["response"]
            body = response.json()
            job = wait_final(client, body["id"])
            history = attempts(client, body["id"])
            calls = db_rows(service.database_path,
                            "SELECT a.seq, c.purpose FROM llm_calls c JOIN attempts a "
                            "ON c.attempt_id = a.id WHERE c.job_id = ? ORDER BY a.seq",
                            body["id"])

    assert lease >= budget_s + planner_s + FAST_LEASE_MARGIN_S - 0.01, lease
    assert response.status_code == 202, response.text
    assert answered["elapsed"] < budget_s + 4, answered["elapsed"]
    assert "budget" in body["fast"]["failure_message"], body["fast"]
    assert body["fast"]["failure_reason"] == "llm_timeout", body["fast"]
    # The 3 s budget ran out long before the 30 s try timeout: only the budget is named.
    assert "raise DUPLEX_FAST_BUDGET_S;" in body["fast"]["failure_message"], body["fast"]
    assert len(stalled.times) == 1  # not retried within the request
    # The slow system's first call came only after the fast path had let the job go (its budget
    # runs from just before its request arrived: a quarter second covers the sending).
    assert repaired.times and min(repaired.times) >= stalled.times[0] + budget_s - 0.25
    assert job["status"] == "succeeded" and job["system"] == "slow", job

    seqs = [a["seq"] for a in history]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs), seqs
    assert len({a["id"] for a in history}) == len(history)
    assert (history[0]["system"], history[0]["kind"], history[0]["round"]) == ("fast", "fast", 0)
    assert [a["system"] for a in history[1:]] == ["slow"] * (len(history) - 1)
    rounds = [a["round"] for a in history[1:]]
    assert rounds == list(range(1, len(rounds) + 1)), rounds
    assert history[-1]["outcome"] == "succeeded"
    # Each model call stored once, with the attempt that made it.
    assert [purpose for _, purpose in calls].count("extract") == 1, calls
    assert calls[0] == (history[0]["seq"], "extract"), calls
    assert len(calls) == len(stalled.times) + len(repaired.times), calls
