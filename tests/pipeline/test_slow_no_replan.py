"""No wasted budget: a repair whose problem equals one already planned for the job is not
planned again; the job ends ``no_progress`` at once. Real ``duplex serve`` (in-process worker),
Fast Downward; the fast and the slow model are scripted fakes over HTTP.

What the planner did is read from the stored attempts: a planned round has the planner's
output and its time; a round stopped before the planner has neither.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from typing import Any

import pytest
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    MISSING_ARM_EMPTY,
    STILL_BROKEN,
    Service,
    attempts,
    post_plan,
    repair_answer,
    running_service,
    wait_final,
)

MAX_ROUNDS = 4


@pytest.fixture(scope="module")
def fakes() -> Iterator[tuple[FakeLLM, FakeLLM]]:
    with FakeLLM() as fast, FakeLLM() as slow:
        fast.set_default(Reply.json(MISSING_ARM_EMPTY))  # unsolvable: no (arm-empty)
        yield fast, slow


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory,
            fakes: tuple[FakeLLM, FakeLLM]) -> Iterator[Service]:
    fast, slow = fakes
    with running_service(tmp_path_factory.mktemp("noreplan"), database="noreplan.db",
                         mark=f"noreplan-{uuid.uuid4().hex[:8]}", redis_url=None,
                         slow_url=slow.url, fast_url=fast.url,
                         DUPLEX_MAX_REPAIR_ROUNDS=str(MAX_ROUNDS)) as svc:
        yield svc


def _planned(attempt: dict[str, Any]) -> bool:
    return attempt["planner_output"] is not None or "planner_s" in attempt["timings"]


@pytest.mark.parametrize("repeats", ["the_fast_attempt", "its_own_first_round"])
def test_a_repeated_revision_is_not_planned_again(
        service: Service, fakes: tuple[FakeLLM, FakeLLM], repeats: str) -> None:
    _, slow = fakes
    marker = f"R{uuid.uuid4().hex[:10]}"
    # The same revision every round: the fast attempt's own problem, or a new one (still
    # unsolvable) that round 1 plans and round 2 repeats.
    same = MISSING_ARM_EMPTY if repeats == "the_fast_attempt" else STILL_BROKEN
    slow.when(marker, Reply.json(repair_answer(same)))
    with service.client() as client:
        response = post_plan(client, marker)
        assert response.status_code == 202, response.text
        job = wait_final(client, response.json()["id"])
        history = attempts(client, job["id"])

    assert job["status"] == "failed" and job["failure_reason"] == "no_progress", job
    assert job["system"] == "slow"
    fast, *rounds = history
    assert _planned(fast) and fast["failure_reason"] == "unsolvable"
    planned_before = [fast] if repeats == "the_fast_attempt" else [fast, rounds[0]]
    repeat = rounds[-1]
    assert len(rounds) == len(planned_before) == job["rounds_used"], history
    assert all(_planned(a) and a["failure_reason"] == "unsolvable" for a in planned_before)
    # The repeat: its model call and its revision are stored, the planner never ran for it.
    assert (repeat["kind"], repeat["failure_reason"]) == ("llm_repair", "no_progress")
    assert not _planned(repeat) and repeat["planner_outcome"] is None, repeat
    assert len(repeat["llm_calls"]) == 1
    assert repeat["revision"]["id"] == planned_before[-1]["revision"]["id"]
    assert "identical" in (repeat["failure_message"] or ""), repeat
    # It stopped there: no further round asked the model.
    asked = [r for r in slow.requests if marker in r.last_user_message]
    assert len(asked) == len(rounds) < MAX_ROUNDS
