"""Never a wrong success: a fast model that fails the way weak models fail never gets a job
``succeeded`` with a plan that is wrong for the task.

Over real HTTP: ``duplex serve`` (embedded worker, SQLite) with the scripted fake
(tests/fakes/fake_llm.py) as the fast model, answering in each job the way SmolLM2-135M and other
weak models were seen to answer: glued arguments, an invented object in the goal, an object
named after a predicate, the goal replaced by init facts, an empty goal, the worked example's
facts copied for another task, malformed JSON, a loop
until ``max_tokens``, a stall past the timeout. With a slow model that answers right each job
ends succeeded by the slow system, its plan valid on the task's ground truth; with none, each
ends failed with its real reason.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from fakes.fake_llm import FakeLLM, Reply, copy_worked_example
from support.slow import Service, attempts, repair_answer, running_service, wait_final

from app.config import BUILTIN_DOMAINS_DIR
from app.planning.check import check_extraction
from app.planning.domains.spec import load_domain_dir
from app.planning.mapper import to_problem_pddl
from app.planning.validate.validator import validate_texts

TASK = ("You have 4 blocks. b1 is on the table. b2 is on top of b1. b3 is on the table. "
        "b4 is on top of b3. b2 is clear. b4 is clear. Your arm is empty. "
        "Your goal is to move the blocks. b1 should be on top of b4. b3 should be on top of b2.")


def _facts(*facts: tuple[str, ...]) -> list[dict[str, Any]]:
    return [{"predicate": f[0], "args": list(f[1:])} for f in facts]


BLOCKS = [{"name": f"b{i}", "type": "block"} for i in range(1, 5)]
INIT = _facts(("on-table", "b1"), ("on", "b2", "b1"), ("on-table", "b3"), ("on", "b4", "b3"),
              ("clear", "b2"), ("clear", "b4"), ("arm-empty",))
TRUTH: dict[str, Any] = {"objects": BLOCKS, "init": INIT,
                         "goal": _facts(("on", "b1", "b4"), ("on", "b3", "b2"))}
"""What the task says: the slow model's answer, and the ground truth plans are judged on."""


def _loop_until_max_tokens(request: dict[str, Any]) -> Reply:
    """A model that repeats itself until the server stops it at the request's max_tokens."""
    limit = int(request.get("max_tokens") or 100_000)
    item = '{"name": "b1", "type": "block"}, '
    return Reply(content='{"objects": [' + item * max(1, limit // 12), finish_reason="length")


WEAK: dict[str, tuple[Any, str]] = {
    # name: (the fast model's answer, the fast attempt's failure reason)
    "glued_arguments": (Reply.json({
        "objects": [{"name": "b1, b2, b3, b4", "type": "block"}],
        "init": _facts(("holding", "b1, b2, b3")),
        "goal": _facts(("on-table", "b1, b2, b3")),
    }), "invalid_extraction"),
    "invented_goal_object": (Reply.json({
        "objects": [*BLOCKS, {"name": "b9", "type": "block"}], "init": INIT,
        "goal": _facts(("on", "b1", "b4"), ("on", "b9", "b2")),
    }), "ungrounded_extraction"),
    "object_named_like_a_predicate": (Reply.json({
        "objects": [*BLOCKS, {"name": "on-table", "type": "block"}],
        "init": [*INIT, *_facts(("on-table", "on-table"))],
        "goal": _facts(("on", "b1", "b4"), ("on", "b3", "on-table")),
    }), "ungrounded_extraction"),
    "goal_replaced_by_init": (Reply.json({
        "objects": BLOCKS, "init": INIT, "goal": _facts(("on", "b2", "b1"), ("on", "b4", "b3")),
    }), "goal_already_true"),
    "empty_goal": (Reply.json({"objects": BLOCKS, "init": INIT, "goal": []}),
                   "invalid_extraction"),
    # Right names, wrong facts: the worked example's answer, whatever the task says.
    "copied_worked_example": (copy_worked_example, "copied_example"),
    "malformed_json": (Reply.malformed(), "extraction_error"),
    "loop_until_max_tokens": (_loop_until_max_tokens, "extraction_error"),
    "stall_past_the_timeout": (Reply.json(TRUTH, delay_s=30), "llm_timeout"),
}


def _valid_on_truth(plan: list[str]) -> bool:
    spec = load_domain_dir(BUILTIN_DOMAINS_DIR / "blocksworld")
    problem = to_problem_pddl(spec.model, check_extraction(spec.model, TRUTH).extraction)
    return validate_texts(spec.pddl_text, problem, plan).valid


def _marker() -> str:
    return f"W{uuid.uuid4().hex[:10]}"


def _script(fake: FakeLLM, marker: str, answer: Any) -> None:
    fake.when(marker, answer)


@pytest.fixture(scope="module")
def fakes() -> Iterator[tuple[FakeLLM, FakeLLM]]:
    with FakeLLM() as fast, FakeLLM() as slow:
        yield fast, slow


def _service(tmp: Path, fakes: tuple[FakeLLM, FakeLLM], *, slow_model: bool
             ) -> Iterator[Service]:
    fast, slow = fakes
    with running_service(
        tmp, database="weak.db", mark=_marker(), redis_url=None, fast_url=fast.url,
        slow_url=slow.url if slow_model else None, DUPLEX_LLM_TIMEOUT_S="3",
    ) as service:
        yield service


@pytest.fixture(scope="module")
def repairing(tmp_path_factory: pytest.TempPathFactory, fakes: tuple[FakeLLM, FakeLLM]
              ) -> Iterator[Service]:
    yield from _service(tmp_path_factory.mktemp("repairing"), fakes, slow_model=True)


@pytest.fixture(scope="module")
def bare(tmp_path_factory: pytest.TempPathFactory, fakes: tuple[FakeLLM, FakeLLM]
         ) -> Iterator[Service]:
    yield from _service(tmp_path_factory.mktemp("bare"), fakes, slow_model=False)


def _submit(client: httpx.Client, marker: str) -> httpx.Response:
    return client.post("/v1/plans", json={"domain": "blocksworld",
                                          "task": f"Job {marker}. {TASK}"}, timeout=60)


def _sent_max_tokens(fake: FakeLLM, marker: str) -> list[int | None]:
    return [(r.body or {}).get("max_tokens") for r in fake.completion_requests
            if marker in r.last_user_message]


@pytest.mark.parametrize("shape", sorted(WEAK))
def test_a_weak_fast_model_is_repaired_by_a_right_slow_one(
    shape: str, repairing: Service, fakes: tuple[FakeLLM, FakeLLM],
) -> None:
    fast, slow = fakes
    answer, reason = WEAK[shape]
    marker = _marker()
    _script(fast, marker, answer)
    _script(slow, marker, Reply.json(repair_answer(TRUTH)))
    with repairing.client() as client:
        response = _submit(client, marker)
        assert response.status_code == 202, response.text
        body = response.json()
        assert body["fast"]["failure_reason"] == reason, body["fast"]
        job = wait_final(client, body["id"])
        history = attempts(client, body["id"])
    assert job["status"] == "succeeded" and job["system"] == "slow", job
    assert _valid_on_truth(job["plan"]), job["plan"]
    assert (history[0]["system"], history[0]["kind"]) == ("fast", "fast")
    assert history[-1]["kind"] == "llm_repair"
    # Every call was bounded, so a model that loops stops.
    assert all(isinstance(n, int) and n > 0 for n in _sent_max_tokens(fast, marker))


@pytest.mark.parametrize("shape", sorted(WEAK))
def test_without_a_slow_model_a_weak_answer_fails_with_its_reason(
    shape: str, bare: Service, fakes: tuple[FakeLLM, FakeLLM],
) -> None:
    fast, _ = fakes
    answer, reason = WEAK[shape]
    marker = _marker()
    _script(fast, marker, answer)
    with bare.client() as client:
        response = _submit(client, marker)
        body = response.json()
        job = body if body["status"] in ("failed", "succeeded") else wait_final(client, body["id"])
    assert job["status"] == "failed", job
    assert job["failure_reason"] == reason, job
    assert not job.get("plan")

