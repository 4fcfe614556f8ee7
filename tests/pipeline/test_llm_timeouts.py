"""A job says why, in its own body: a model that gives no answer in time is ``llm_timeout``, its
message naming the wait and the setting to raise; an answer that is not JSON stays
``extraction_error``; the failure message of a job the slow system worked on sums up what each
round met; and every attempt stores when it really started and ended.

In process for the fast path's reasons (our client against the scripted fake over HTTP) and the
policy's messages; over real HTTP for whole jobs: ``duplex serve`` (embedded worker, SQLite) with
the scripted fake (tests/fakes/fake_llm.py) as the fast and the slow model.
"""

from __future__ import annotations

import asyncio
import uuid
from collections.abc import Iterator
from datetime import datetime
from pathlib import Path
from typing import Any

import httpx
import pytest
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    STILL_BROKEN,
    Service,
    attempts,
    db_rows,
    post_plan,
    repair_answer,
    running_service,
    wait_final,
)

from app.config import BUILTIN_DOMAINS_DIR
from app.llm.client import LLMClient, LLMConfig
from app.llm.records import LLMTimeout
from app.outcomes import FailureReason, RoundKind
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import FastContext, run_fast
from app.pipeline.policy import (
    SUMMARY_CHARS,
    FailedAttempt,
    JobState,
    RoundOutcome,
    Stop,
    decide,
    rounds_summary,
)
from app.pipeline.records import Attempt
from app.pipeline.timeouts import timeout_message
from app.planning.domains.spec import DomainSpec, load_domain_dir
from app.planning.downward.solve import SolverLimits

SPEC: DomainSpec = load_domain_dir(BUILTIN_DOMAINS_DIR / "blocksworld")
TASK = ("Block b1 is on top of block b2, and b2 is on the table; the arm is empty. "
        "Put b2 on top of b1.")
STALL_S = 30.0
"""Far past every limit here: the model never answers in time."""
SLOW_TIMEOUT = "the slow model gave no answer within 1 s, raise DUPLEX_LLM_TIMEOUT_S"
"""What a slow round that timed out met, as the job's summary says it (1 s timeout, no retry)."""


def _marker() -> str:
    return f"T{uuid.uuid4().hex[:10]}"


def _seconds(attempt: dict[str, Any]) -> float:
    started, finished = (datetime.fromisoformat(attempt[key]) for key in ("started_at",
                                                                          "finished_at"))
    return (finished - started).total_seconds()


async def _fast(config: LLMConfig) -> Attempt:
    async with httpx.AsyncClient() as http:
        ctx = FastContext(llm=LLMClient(config, http), planner_slots=asyncio.Semaphore(1))
        return await run_fast(ctx, SPEC, TASK,
                              budget=PlannerBudget(limits=SolverLimits(time_limit_s=10.0)))


# --- the fast path: a timeout has its own reason -------------------------------------------------


@pytest.mark.parametrize(("timeout_s", "budget_s", "cause", "unnamed"), [
    # The budget ran out long before the try's timeout: only the budget is worth raising.
    (30.0, 1.0, "the fast model gave no answer within its 1 s budget, "
     "raise DUPLEX_FAST_BUDGET_S;", "DUPLEX_LLM_TIMEOUT_S"),
    # The try's own timeout, well inside the budget.
    (1.0, 60.0, "the fast model gave no answer within 1 s, raise DUPLEX_LLM_TIMEOUT_S;",
     "DUPLEX_FAST_BUDGET_S"),
    # Both equal (the defaults are 60 and 60): a budget raised alone would meet the try timeout.
    (1.0, 1.0, "the fast model gave no answer within its 1 s budget, "
     "raise DUPLEX_FAST_BUDGET_S and DUPLEX_LLM_TIMEOUT_S;", None),
], ids=["budget", "try_timeout", "both"])
async def test_a_stalled_fast_call_is_an_llm_timeout_naming_the_setting(
    fake_llm: FakeLLM, timeout_s: float, budget_s: float, cause: str, unnamed: str | None,
) -> None:
    fake_llm.set_default(Reply.json(GOOD_EXTRACTION, delay_s=STALL_S))
    config = LLMConfig(base_url=fake_llm.url, model="small", timeout_s=timeout_s,
                       budget_s=budget_s, max_retries=3, retry_timeouts=False)
    attempt = await _fast(config)

    assert attempt.failure_reason is FailureReason.LLM_TIMEOUT, attempt.failure_message
    assert attempt.failure_message.startswith(cause), attempt.failure_message
    if unnamed is not None:
        assert unnamed not in attempt.failure_message
    (call,) = attempt.llm_calls
    assert call.timeout == LLMTimeout(limit_s=1.0, budget=budget_s <= timeout_s)
    assert [d.code for d in attempt.diagnostics] == ["llm_timeout"]
    # The attempt's own times span the wait.
    assert attempt.started_at is not None and attempt.finished_at is not None
    assert (attempt.finished_at - attempt.started_at).total_seconds() >= 0.9


@pytest.mark.parametrize("answer", [
    Reply.malformed(),
    Reply.text("I am sorry, I cannot help with planning tasks."),
    Reply.error(500, "upstream exploded"),
], ids=["malformed_json", "prose", "server_error"])
async def test_an_answer_that_is_not_json_stays_an_extraction_error(
    fake_llm: FakeLLM, answer: Reply,
) -> None:
    fake_llm.set_default(answer)
    attempt = await _fast(LLMConfig(base_url=fake_llm.url, model="small", max_retries=0,
                                    timeout_s=5.0, budget_s=10.0, retry_timeouts=False))
    assert attempt.failure_reason is FailureReason.EXTRACTION_ERROR, attempt.failure_message
    (call,) = attempt.llm_calls
    assert call.timeout is None and call.to_json()["timeout"] is None
    # No setting would help: none is named.
    assert "DUPLEX_" not in attempt.failure_message, attempt.failure_message


async def test_a_slow_call_retried_past_its_timeouts_says_how_many_tries(
    fake_llm: FakeLLM,
) -> None:
    fake_llm.set_default(Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=STALL_S))
    config = LLMConfig(base_url=fake_llm.url, model="big", timeout_s=0.5, max_retries=1)
    async with httpx.AsyncClient() as http:
        record = await LLMClient(config, http).complete_json(
            [{"role": "user", "content": "repair"}], schema=None)
    assert record.timeout == LLMTimeout(limit_s=0.5, budget=False)
    assert record.to_json()["timeout"] == {"limit_s": 0.5, "budget": False}
    message = timeout_message(record, config, model="slow")
    assert message is not None and message.startswith(
        "the slow model gave no answer within 0.5 s in 2 tries, raise DUPLEX_LLM_TIMEOUT_S; "
        "timeout after 0.5 s"), message


# --- the job's message: what each round met ------------------------------------------------------


def _round(n: int, reason: FailureReason, message: str, *, asked: bool = True) -> RoundOutcome:
    return RoundOutcome(n, reason, message, asked)


def _exhausted(rounds: tuple[RoundOutcome, ...]) -> JobState:
    return JobState(model=SPEC.model, last=FailedAttempt(rounds[-1].reason),
                    last_message=rounds[-1].message, slow_rounds=len(rounds),
                    max_rounds=len(rounds), kinds_done=frozenset({RoundKind.LLM_REPAIR}),
                    slow_model=True, rounds=rounds)


TIMED_OUT = f"{SLOW_TIMEOUT}; timeout after 1 s"


def test_every_model_round_timed_out_ends_the_job_with_llm_timeout() -> None:
    state = _exhausted((_round(1, FailureReason.LLM_TIMEOUT, TIMED_OUT),
                        _round(2, FailureReason.LLM_TIMEOUT, TIMED_OUT)))
    assert decide(state) == Stop(
        FailureReason.LLM_TIMEOUT,
        f"the slow model gave no usable revision in 2 round(s): rounds 1-2 llm_timeout "
        f"({SLOW_TIMEOUT})")


def test_a_job_with_mixed_rounds_lists_each_round() -> None:
    state = _exhausted((
        _round(1, FailureReason.UNSOLVABLE, "the search proved the problem unsolvable",
               asked=False),
        _round(2, FailureReason.LLM_TIMEOUT, TIMED_OUT),
        _round(3, FailureReason.INVALID_EXTRACTION,
               "unknown predicate 'holding-it'; object b9 has no type"),
        _round(4, FailureReason.SLOW_LLM_ERROR, "the answer has no 'extraction' object"),
    ))
    assert decide(state) == Stop(
        FailureReason.SLOW_LLM_ERROR,
        "the slow model gave no usable revision in 4 round(s): "
        "round 1 unsolvable (the search proved the problem unsolvable); "
        f"round 2 llm_timeout ({SLOW_TIMEOUT}); "
        "round 3 invalid_extraction (unknown predicate 'holding-it'); "
        "round 4 slow_llm_error (the answer has no 'extraction' object)")


def test_rounds_used_up_on_planning_failures_list_each_round() -> None:
    state = _exhausted((_round(1, FailureReason.LLM_TIMEOUT, TIMED_OUT),
                        _round(2, FailureReason.UNSOLVABLE, "no plan exists")))
    assert decide(state) == Stop(
        FailureReason.ROUNDS_EXHAUSTED,
        f"no valid plan after 2 repair round(s): round 1 llm_timeout ({SLOW_TIMEOUT}); "
        "round 2 unsolvable (no plan exists)")


def test_no_repair_after_several_rounds_keeps_the_root_cause_and_lists_the_rounds() -> None:
    rounds = (_round(1, FailureReason.PLANNER_TIMEOUT, "no plan within 500 s", asked=False),
              _round(2, FailureReason.UNSOLVABLE, "no plan exists", asked=False))
    state = JobState(model=SPEC.model, last=FailedAttempt(FailureReason.UNSOLVABLE),
                     last_message="no plan exists", slow_rounds=2, max_rounds=4,
                     kinds_done=frozenset({RoundKind.REPLAN}), slow_model=False, rounds=rounds)
    decided = decide(state)
    assert isinstance(decided, Stop) and decided.reason is FailureReason.UNSOLVABLE, decided
    assert decided.message == ("no plan exists; rounds: round 1 planner_timeout (no plan within "
                               "500 s); round 2 unsolvable (no plan exists)"), decided
    # After one round the message is that round's own: nothing to add.
    alone = decide(JobState(model=SPEC.model, last=FailedAttempt(FailureReason.UNSOLVABLE),
                            last_message="no plan exists", slow_rounds=1, max_rounds=4,
                            kinds_done=frozenset({RoundKind.REPLAN}), slow_model=False,
                            rounds=rounds[1:]))
    assert isinstance(alone, Stop) and alone.message == "no plan exists", alone


def test_the_summary_is_bounded() -> None:
    rounds = [_round(n, FailureReason.UNSOLVABLE, f"cause {n} " + "x" * 500)
              for n in range(1, 21)]
    summary = rounds_summary(rounds)
    assert len(summary) <= SUMMARY_CHARS and summary.endswith("…"), len(summary)
    assert summary.startswith("round 1 unsolvable (cause 1 xxx"), summary
    assert rounds_summary([]) == ""


# --- over HTTP: whole jobs -----------------------------------------------------------------------


def test_a_stalled_fast_model_without_a_slow_one_fails_the_job_with_llm_timeout(
    tmp_path: Path,
) -> None:
    """The issue's case on the fast path: the budget runs out; the job says so, names
    DUPLEX_FAST_BUDGET_S, and its attempt's stored times span the wait."""
    marker = _marker()
    with FakeLLM() as fast:
        fast.set_default(Reply.json(GOOD_EXTRACTION, delay_s=STALL_S))
        with running_service(
            tmp_path, database="fast.db", mark=marker, redis_url=None, slow_url=None,
            fast_url=fast.url, DUPLEX_FAST_BUDGET_S="2", DUPLEX_LLM_TIMEOUT_S="30",
        ) as service, service.client() as client:
            response = post_plan(client, marker)
            job = response.json()
            history = attempts(client, job["id"])
            stored = db_rows(service.database_path,
                             "SELECT started_at, finished_at FROM attempts WHERE job_id = ?",
                             job["id"])

    assert response.status_code == 200, response.text
    assert job["status"] == "failed" and job["failure_reason"] == "llm_timeout", job
    assert job["failure_message"].startswith(
        "the fast model gave no answer within its 2 s budget, raise DUPLEX_FAST_BUDGET_S;"), job
    assert "DUPLEX_LLM_TIMEOUT_S" not in job["failure_message"], job
    (attempt,) = history
    assert attempt["failure_reason"] == "llm_timeout", attempt
    assert attempt["llm_calls"][0]["error"].startswith("timeout after"), attempt
    assert _seconds(attempt) >= 1.9, attempt
    ((started, finished),) = stored
    assert str(started) < str(finished), stored


@pytest.fixture(scope="module")
def slow_service(tmp_path_factory: pytest.TempPathFactory
                 ) -> Iterator[tuple[Service, FakeLLM]]:
    """Fast model: an unsolvable extraction at once; slow model: scripted per job; a 1 s LLM
    timeout, no retry within a call, three repair rounds."""
    tmp = tmp_path_factory.mktemp("timeouts")
    with FakeLLM() as fast, FakeLLM() as slow:
        fast.set_default(Reply.json(MISSING_ARM_EMPTY))
        with running_service(
            tmp, database="slow.db", mark=_marker(), redis_url=None, slow_url=slow.url,
            fast_url=fast.url, DUPLEX_LLM_TIMEOUT_S="1", DUPLEX_MAX_REPAIR_ROUNDS="3",
        ) as service:
            yield service, slow


def test_a_slow_model_that_always_times_out_fails_the_job_with_llm_timeout(
    slow_service: tuple[Service, FakeLLM],
) -> None:
    service, slow = slow_service
    marker = _marker()
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=STALL_S))
    with service.client() as client:
        response = post_plan(client, marker)
        assert response.status_code == 202, response.text
        job = wait_final(client, response.json()["id"], seconds=60)
        history = attempts(client, job["id"])

    assert job["status"] == "failed" and job["failure_reason"] == "llm_timeout", job
    assert job["failure_message"] == (
        f"the slow model gave no usable revision in 3 round(s): rounds 1-3 llm_timeout "
        f"({SLOW_TIMEOUT})"), job
    rounds = [a for a in history if a["system"] == "slow"]
    assert [(a["round"], a["failure_reason"]) for a in rounds] == [
        (1, "llm_timeout"), (2, "llm_timeout"), (3, "llm_timeout")]
    assert all(a["failure_message"].startswith(SLOW_TIMEOUT) for a in rounds), rounds
    # Each round waited its second on the model, and its stored times say so.
    assert all(_seconds(a) >= 0.9 for a in rounds), [(a["started_at"], a["finished_at"])
                                                      for a in rounds]
    assert history[0]["started_at"] < history[0]["finished_at"], history[0]


def test_a_job_with_mixed_rounds_says_what_each_round_met(
    slow_service: tuple[Service, FakeLLM],
) -> None:
    service, slow = slow_service
    marker = _marker()
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=STALL_S), times=1)
    slow.when(marker, Reply.json(repair_answer(STILL_BROKEN)), times=1)
    slow.when(marker, Reply.text("Sorry, I would rather write a poem about blocks."))
    with service.client() as client:
        response = post_plan(client, marker)
        assert response.status_code == 202, response.text
        job = wait_final(client, response.json()["id"], seconds=60)
        history = attempts(client, job["id"])

    rounds = [a for a in history if a["system"] == "slow"]
    assert [a["failure_reason"] for a in rounds] == [
        "llm_timeout", "unsolvable", "slow_llm_error"], rounds
    # The model answered in two rounds: more time alone is not the fix.
    assert job["status"] == "failed" and job["failure_reason"] == "slow_llm_error", job
    message = job["failure_message"]
    assert message.startswith("the slow model gave no usable revision in 3 round(s): "
                              f"round 1 llm_timeout ({SLOW_TIMEOUT}); round 2 unsolvable ("), job
    assert "; round 3 slow_llm_error (" in message, job
    assert len(message) <= 200 + SUMMARY_CHARS
