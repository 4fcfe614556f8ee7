"""Two independent readings: a model's plan is answered only when it holds under the offline
reader's reading too, a copied worked example is refused, and a true "nothing to do" succeeds.

The fast model is the scripted fake over real HTTP; the offline reader, Level 1, Fast Downward
and the validator run for real.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Iterator
from pathlib import Path
from typing import Any

import fakes.fake_llm as fake_llm_server
import httpx
import pytest
from fakes.fake_llm import FakeLLM, Reply, copy_worked_example
from support.slow import attempts, running_service, wait_final

from app.benchmark.suite import load_suite
from app.benchmark.systems import ground_truth_text
from app.config import BUILTIN_DOMAINS_DIR
from app.llm.client import LLMClient, LLMConfig
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import FastContext, run_fast
from app.pipeline.observation import Observation, read_observation
from app.pipeline.records import Attempt, FailureReason
from app.pipeline.second_reading import goal_part, read_with_rules
from app.planning import check_extraction
from app.planning.corroborate import COPIED_EXAMPLE_SIMILARITY, example_similarity
from app.planning.domains.library import DomainLibrary, load_library
from app.planning.domains.spec import DomainSpec
from app.planning.downward.solve import SolverLimits
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_task

fake_llm = fake_llm_server.fake_llm

BENCH = Path(__file__).resolve().parents[3] / "shared" / "bench"
BUDGET = PlannerBudget(limits=SolverLimits(time_limit_s=20.0))
SUITES = [
    ("llmp/barman", "barman"), ("llmp/blocksworld", "blocksworld"),
    ("llmp/floortile", "floortile"), ("llmp/grippers", "grippers"), ("llmp/storage", "storage"),
    ("llmp/termes", "termes"), ("llmp/tyreworld", "tyreworld"), ("visitall", "visitall"),
    ("delta/pc", "pc"), ("delta/clean", "cleaning"), ("delta/dining", "dining"),
    ("delta/office", "office"),
]
needs_bench = pytest.mark.skipif(not BENCH.is_dir(), reason="the shared bench data is not here")

FIVE = ("You have 5 blocks. b1 is on the table. b2 is on top of b1. b3 is on the table. "
        "b4 is on top of b3. b5 is on the table. b2 is clear. b4 is clear. b5 is clear. "
        "Your arm is empty. Your goal is to move the blocks. b1 should be on top of b4. "
        "b3 should be on top of b2.")
DONE = ("You have 2 blocks. b1 is on top of b2. b2 is on the table. b1 is clear. "
        "Your arm is empty. Your goal is to move the blocks. b1 should be on top of b2.")
UNREAD_INIT = "The lamp glows softly over the workbench."
"""A sentence the offline reader cannot read (not a goal sentence): its reading is incomplete."""


def _facts(*facts: tuple[str, ...]) -> list[dict[str, Any]]:
    return [{"predicate": f[0], "args": list(f[1:])} for f in facts]


FIVE_BLOCKS = [{"name": f"b{i}", "type": "block"} for i in range(1, 6)]
FIVE_INIT = _facts(("on-table", "b1"), ("on", "b2", "b1"), ("on-table", "b3"),
                   ("on", "b4", "b3"), ("on-table", "b5"), ("clear", "b2"), ("clear", "b4"),
                   ("clear", "b5"), ("arm-empty",))
FIVE_TRUTH = {"objects": FIVE_BLOCKS, "init": FIVE_INIT,
              "goal": _facts(("on", "b1", "b4"), ("on", "b3", "b2"))}
DONE_TRUTH = {"objects": FIVE_BLOCKS[:2],
              "init": _facts(("on", "b1", "b2"), ("on-table", "b2"), ("clear", "b1"),
                             ("arm-empty",)),
              "goal": _facts(("on", "b1", "b2"))}


@pytest.fixture(scope="module")
def library() -> DomainLibrary:
    return load_library(BUILTIN_DOMAINS_DIR, validate=False)


@pytest.fixture
async def client(fake_llm: FakeLLM) -> AsyncIterator[LLMClient]:
    async with httpx.AsyncClient() as http:
        yield LLMClient(LLMConfig(base_url=fake_llm.url, model="small", max_retries=0), http)


async def fast(llm: LLMClient, spec: DomainSpec, text: str, observation: Any = None) -> Attempt:
    ctx = FastContext(llm=llm, planner_slots=asyncio.Semaphore(2))
    return await run_fast(ctx, spec, text, observation, budget=BUDGET)


def _blocks(library: DomainLibrary) -> DomainSpec:
    spec = library.get("blocksworld")
    assert spec is not None
    return spec


def _codes(attempt: Attempt) -> set[str]:
    return {d.code for d in attempt.diagnostics}


async def test_agreeing_readings_answer_the_plan_corroborated(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    fake_llm.queue(Reply.json(FIVE_TRUTH))
    attempt = await fast(client, _blocks(library), FIVE)
    assert attempt.succeeded, attempt.failure_message
    seen = attempt.corroboration
    assert seen is not None and seen.complete and seen.agrees and seen.corroborated
    assert attempt.summary()["corroboration"]["corroborated"] is True


async def test_a_disagreeing_goal_fact_is_refused_and_named(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    # The model reads one goal sentence of two: its plan is valid on its own problem only.
    fake_llm.queue(Reply.json({**FIVE_TRUTH, "goal": _facts(("on", "b1", "b4"))}))
    attempt = await fast(client, _blocks(library), FIVE)
    assert attempt.failure_reason is FailureReason.READINGS_DISAGREE
    assert attempt.validation is not None and attempt.validation.valid  # on the model's own
    assert "(on b3 b2)" in attempt.failure_message
    finding = next(d for d in attempt.diagnostics if d.code == "readings_disagree")
    assert finding.level == 2 and "(on b3 b2)" in finding.subject
    seen = attempt.corroboration
    assert seen is not None and seen.plan_holds is False and not seen.corroborated
    assert seen.goal.only_reader == ("(on b3 b2)",) and not seen.goal.only_model


async def test_a_disagreeing_init_fact_the_plan_does_not_need_is_answered_and_reported(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    init = [f for f in FIVE_INIT if f != {"predicate": "clear", "args": ["b5"]}]
    fake_llm.queue(Reply.json({**FIVE_TRUTH, "init": init}))
    attempt = await fast(client, _blocks(library), FIVE)
    assert attempt.succeeded, attempt.failure_message
    seen = attempt.corroboration
    assert seen is not None and seen.corroborated and not seen.agrees
    assert seen.init.only_reader == ("(clear b5)",) and not seen.init.only_model


async def test_an_init_fact_the_plan_relies_on_that_the_text_contradicts_is_refused(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    # "b1 is clear" though b2 is on it: the model's plan picks b1 up from under b2.
    init = [f for f in FIVE_INIT if f["args"] != ["b2", "b1"]]
    init += _facts(("on-table", "b2"), ("clear", "b1"))
    fake_llm.queue(Reply.json({**FIVE_TRUTH, "init": init}))
    attempt = await fast(client, _blocks(library), FIVE)
    assert attempt.failure_reason is FailureReason.READINGS_DISAGREE, attempt.failure_message
    assert "(on b2 b1)" in attempt.failure_message


async def test_an_incomplete_second_reading_leaves_the_answer_uncorroborated(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    fake_llm.queue(Reply.json(FIVE_TRUTH))
    attempt = await fast(client, _blocks(library), f"{UNREAD_INIT} {FIVE}")
    assert attempt.succeeded, attempt.failure_message
    seen = attempt.corroboration
    assert seen is not None and not seen.complete and seen.plan_holds is None
    assert not seen.corroborated and seen.unread == (UNREAD_INIT.rstrip("."),)


async def test_a_goal_that_holds_is_answered_empty_when_the_reading_confirms_it(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    fake_llm.queue(Reply.json(DONE_TRUTH))
    attempt = await fast(client, _blocks(library), DONE)
    assert attempt.succeeded, attempt.failure_message
    assert attempt.plan == () and len(attempt.llm_calls) == 1
    note = next(d for d in attempt.diagnostics if d.code == "goal_already_true")
    assert note.severity.value == "info"
    assert attempt.corroboration is not None and attempt.corroboration.corroborated


async def test_a_goal_copied_from_the_init_is_refused_where_the_reader_read_the_goal(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    copied = {**FIVE_TRUTH, "goal": _facts(("on", "b2", "b1"), ("on", "b4", "b3"))}
    for text in (FIVE, f"{UNREAD_INIT} {FIVE}"):  # whole text read; goal read, init not
        fake_llm.clear()
        fake_llm.set_default(Reply.json(copied))
        attempt = await fast(client, _blocks(library), text)
        assert attempt.failure_reason is FailureReason.GOAL_ALREADY_TRUE, text
        # The reader read the goal sentences: no second model call is asked to confirm.
        assert len(fake_llm.completion_requests) == 1


async def test_without_the_goal_read_a_second_model_call_on_the_goal_sentences_confirms(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    text = DONE.replace("b1 should be on top of b2.", "Make b1 rest snugly upon b2, with love.")
    assert not read_with_rules(_blocks(library), text, Observation()).reading.goal_complete
    fake_llm.queue(Reply.json(DONE_TRUTH),
                   Reply.json({"objects": DONE_TRUTH["objects"], "init": [],
                               "goal": DONE_TRUTH["goal"]}))
    attempt = await fast(client, _blocks(library), text)
    assert attempt.succeeded, attempt.failure_message
    assert attempt.plan == () and len(attempt.llm_calls) == 2
    reread = fake_llm.completion_requests[1].last_user_message
    # The goal sentences alone: no initial state to copy a goal from.
    assert "Make b1 rest snugly upon b2" in reread and "b2 is on the table" not in reread
    assert goal_part(text) in reread


async def test_a_second_model_call_that_reads_another_goal_does_not_confirm(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    text = DONE.replace("b1 should be on top of b2.", "Make b1 rest snugly upon b2, with love.")
    fake_llm.queue(Reply.json(DONE_TRUTH),
                   Reply.json({"objects": DONE_TRUTH["objects"], "init": [],
                               "goal": _facts(("on", "b2", "b1"))}))
    attempt = await fast(client, _blocks(library), text)
    assert attempt.failure_reason is FailureReason.GOAL_ALREADY_TRUE
    assert "goal_not_confirmed" in _codes(attempt) and len(attempt.llm_calls) == 2


async def test_a_text_without_goal_sentences_is_never_confirmed(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    text = DONE.split(" Your goal")[0]
    fake_llm.set_default(Reply.json(DONE_TRUTH))
    attempt = await fast(client, _blocks(library), text)
    assert not attempt.succeeded
    assert len(fake_llm.completion_requests) == 1  # nothing to re-read


async def test_the_worked_example_answered_for_its_own_task_is_not_a_copy(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec = _blocks(library)
    fake_llm.set_default(copy_worked_example)
    attempt = await fast(client, spec, spec.example_task)
    assert attempt.succeeded, attempt.failure_message
    assert attempt.corroboration is not None and attempt.corroboration.corroborated


@needs_bench
@pytest.mark.parametrize(("folder", "domain"), SUITES, ids=[s[0] for s in SUITES])
async def test_the_worked_example_copied_for_another_task_never_succeeds(
    folder: str, domain: str, library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec = library.get(domain)
    assert spec is not None
    suite = load_suite(BENCH / folder)
    fake_llm.set_default(copy_worked_example)
    for task in suite.tasks:
        attempt = await fast(client, spec, task.text, task.observation)
        assert not attempt.succeeded, (task.id, attempt.plan)
        assert attempt.failure_reason in {
            FailureReason.COPIED_EXAMPLE, FailureReason.READINGS_DISAGREE,
            FailureReason.UNGROUNDED_EXTRACTION, FailureReason.INVALID_EXTRACTION,
            FailureReason.GOAL_ALREADY_TRUE, FailureReason.UNSOLVABLE,
        }, (task.id, attempt.failure_reason, attempt.failure_message)


@needs_bench
def test_no_true_answer_for_a_suite_task_looks_like_a_copy(library: DomainLibrary) -> None:
    """The threshold is above what a true answer for another task shares with the example: the
    ground truth, less what the task's observation states (a model answers only the text)."""
    highest = 0.0
    for folder, domain in SUITES:
        spec = library.get(domain)
        assert spec is not None
        suite = load_suite(BENCH / folder)
        for task in suite.tasks:
            problem = parse_task(suite.domain_text, ground_truth_text(suite, task)).problem
            truth = Extraction.from_problem(problem)
            known = read_observation(spec, task.observation).facts
            if known is not None:
                seen, facts = {o.name for o in known.objects}, set(known.init)
                truth = Extraction(tuple(o for o in truth.objects if o.name not in seen),
                                   tuple(f for f in truth.init if f not in facts), truth.goal)
            checked = check_extraction(spec.model, truth).extraction
            similarity = example_similarity(spec, checked, task.text)
            assert similarity is not None, (folder, task.id)
            highest = max(highest, similarity)
    assert 0.85 < highest < COPIED_EXAMPLE_SIMILARITY, highest


# --- over HTTP: the job body and the attempt JSON ---------------------------------------------


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, FakeLLM]]:
    with FakeLLM() as model, running_service(
        tmp_path_factory.mktemp("second-reading"), database="second.db", mark="SR",
        redis_url=None, fast_url=model.url, slow_url=None, DUPLEX_LLM_TIMEOUT_S="5",
    ) as service:
        yield service, model


def _plan(client: httpx.Client, task: str) -> dict[str, Any]:
    response = client.post("/v1/plans", json={"domain": "blocksworld", "task": task}, timeout=60)
    assert response.status_code in (200, 202), response.text
    body = response.json()
    return body if body["status"] in ("succeeded", "failed") else wait_final(client, body["id"])


def test_the_job_says_corroborated_and_the_attempt_shows_the_difference(
    served: tuple[Any, FakeLLM],
) -> None:
    service, model = served
    model.queue(Reply.json(FIVE_TRUTH), Reply.json(FIVE_TRUTH),
                Reply.json({**FIVE_TRUTH, "goal": _facts(("on", "b1", "b4"))}))
    with service.client() as client:  # one request at a time: the queue answers them in order
        agreed = _plan(client, FIVE)
        unread = _plan(client, f"{UNREAD_INIT} {FIVE}")
        refused = _plan(client, FIVE.replace("You have 5 blocks.", "There are 5 blocks."))
        history = attempts(client, refused["id"])
    assert agreed["status"] == "succeeded" and agreed["corroborated"] is True, agreed
    assert unread["status"] == "succeeded" and unread["corroborated"] is False, unread
    # No slow model: the disagreement is the job's own failure, with the facts named.
    assert refused["status"] == "failed" and refused["failure_reason"] == "readings_disagree"
    assert refused["corroborated"] is None and "(on b3 b2)" in refused["failure_message"]
    stored = history[0]["corroboration"]
    assert stored["complete"] is True and stored["plan_holds"] is False
    assert stored["goal"] == {"only_model": [], "only_reader": ["(on b3 b2)"]}
