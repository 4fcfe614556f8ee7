"""The fast system end to end over real HTTP: the scripted fake LLM answers, our client calls it,
Level 1, the mapper, Fast Downward and the validator run for real, and every plan is judged on
the suite's ground truth.

The fake's answers are built from the ground truths (what a perfect small model would say), then
corrupted the way small models fail: wrong case, missing types, predicate synonyms, duplicated
facts, constants re-declared, unknown predicates, junk.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import Any

import fakes.fake_llm as fake_llm_server
import httpx
import pytest
from fakes.fake_llm import FakeLLM, Reply

from app.benchmark.outcome import SOLVED
from app.benchmark.runner import BenchJob, run_task
from app.benchmark.suite import Suite, SuiteTask, load_suite
from app.benchmark.systems import BenchContext, ground_truth_text
from app.config import BUILTIN_DOMAINS_DIR
from app.llm.client import LLMClient, LLMConfig
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import FastContext, run_fast
from app.pipeline.observation import read_observation
from app.pipeline.prompts import short_form
from app.pipeline.records import Attempt, FailureReason
from app.planning.domains.library import DomainLibrary, load_library
from app.planning.domains.schema import schema_text
from app.planning.domains.spec import DomainSpec
from app.planning.downward.solve import SolverLimits
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_task

fake_llm = fake_llm_server.fake_llm

BENCH = Path(__file__).resolve().parents[3] / "shared" / "bench"
BUDGET = PlannerBudget(limits=SolverLimits(time_limit_s=20.0))
# (suite folder, built-in domain id, tasks): a few tasks a suite keeps the file fast. floortile's
# ground truths are hard for the planner itself; p01 and p02 are among those that solve quickly.
SUITES = [
    ("llmp/barman", "barman", ("p01",)),
    ("llmp/blocksworld", "blocksworld", ("p01", "p02", "p03")),
    ("llmp/floortile", "floortile", ("p01",)),
    ("llmp/grippers", "grippers", ("p01", "p02")),
    ("llmp/storage", "storage", ("p01", "p02")),
    ("llmp/termes", "termes", ("p01",)),
    ("llmp/tyreworld", "tyreworld", ("p01", "p02")),
    ("visitall", "visitall", ("p01", "p02")),
    ("delta/pc", "pc", ("p01",)),
    ("delta/clean", "cleaning", ("p01",)),
    ("delta/dining", "dining", ("p01",)),
    ("delta/office", "office", ("p01",)),
]

pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="the shared bench data is not here")


@pytest.fixture(scope="module")
def library() -> DomainLibrary:
    return load_library(BUILTIN_DOMAINS_DIR, validate=False)


def _spec(library: DomainLibrary, domain: str) -> DomainSpec:
    spec = library.get(domain)
    if spec is None:
        pytest.skip(f"built-in domain '{domain}' is not in domains/ yet")
    return spec


def _suite(folder: str, ids: tuple[str, ...] | None = None) -> Suite:
    suite = load_suite(BENCH / folder)
    if ids is None:
        return suite
    tasks = tuple(t for t in suite.tasks if t.id in ids)
    return Suite(suite.name, suite.path, suite.domain_text, tasks)


def _one_task(library: DomainLibrary, domain: str, folder: str, task_id: str
              ) -> tuple[DomainSpec, Suite, SuiteTask]:
    """The built-in domain, and its suite cut down to the one task."""
    spec = _spec(library, domain)
    suite = _suite(folder, (task_id,))
    return spec, suite, suite.tasks[0]


def truth(suite: Suite, task: SuiteTask) -> Extraction:
    """The ground truth's own facts: what a perfect extractor would return."""
    return Extraction.from_problem(parse_task(suite.domain_text,
                                              ground_truth_text(suite, task)).problem)


def answer_for(spec: DomainSpec, suite: Suite, task: SuiteTask) -> dict[str, Any]:
    """The ground truth minus what the observation already states: what the text adds."""
    full = truth(suite, task)
    known = read_observation(spec, task.observation).facts
    if known is None:
        return full.to_json()
    known_objects = {o.name for o in known.objects}
    known_init = set(known.init)
    return Extraction(
        objects=tuple(o for o in full.objects if o.name not in known_objects),
        init=tuple(f for f in full.init if f not in known_init),
        goal=full.goal,
    ).to_json()


@pytest.fixture
async def client(fake_llm: FakeLLM) -> AsyncIterator[LLMClient]:
    async with httpx.AsyncClient() as http:
        yield LLMClient(LLMConfig(base_url=fake_llm.url, model="small", max_retries=0), http)


def bench_context(llm: LLMClient) -> BenchContext:
    return BenchContext(llm=llm, slow_llm=None, planner_slots=asyncio.Semaphore(2),
                        budget=BUDGET, slow_budget=BUDGET)


async def fast(llm: LLMClient, spec: DomainSpec, text: str, observation: Any = None) -> Attempt:
    ctx = FastContext(llm=llm, planner_slots=asyncio.Semaphore(2))
    return await run_fast(ctx, spec, text, observation, budget=BUDGET)


def codes(attempt: Attempt) -> set[str]:
    return {d.code for d in attempt.diagnostics}


# --- ground-truth answers: every shared suite solves and validates on its ground truth ---------


@pytest.mark.parametrize(("folder", "domain", "ids"), SUITES, ids=[s[0] for s in SUITES])
async def test_truthful_answers_solve_every_suite_on_the_ground_truth(
    folder: str, domain: str, ids: tuple[str, ...], library: DomainLibrary,
    fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec = _spec(library, domain)
    suite = _suite(folder, ids)
    assert [t.id for t in suite.tasks] == list(ids)
    fake_llm.queue(*(Reply.json(answer_for(spec, suite, t)) for t in suite.tasks))
    job = BenchJob(suite, spec, "fast")
    for task in suite.tasks:
        outcome = await run_task(bench_context(client), job, task)
        gt = truth(suite, task)
        # A goal that already holds is answered too: the complete offline reading confirms it.
        assert outcome.status == SOLVED, (task.id, outcome.message)
        assert outcome.valid and outcome.llm_calls == 1
        assert outcome.prompt_tokens > 0 and outcome.plan_length is not None
        if {f.atom() for f in gt.goal if not f.negated} <= {f.atom() for f in gt.init}:
            assert outcome.plan_length == 0, task.id
        if task.gt_cost is not None:  # DELTA: our planner config is optimal there
            assert outcome.plan_length >= task.gt_cost
    sent = fake_llm.completion_requests
    assert len(sent) == len(suite.tasks)
    for request, task in zip(sent, suite.tasks, strict=True):
        assert task.text.strip() in request.last_user_message


async def test_the_prompt_holds_the_schema_text_and_the_worked_example(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec, suite, task = _one_task(library, "blocksworld", "llmp/blocksworld", "p02")
    fake_llm.queue(Reply.json(answer_for(spec, suite, task)))
    attempt = await fast(client, spec, task.text)
    assert attempt.succeeded
    body = fake_llm.completion_requests[0].body or {}
    prompt = "\n".join(m["content"] for m in body["messages"])
    assert schema_text(spec.model, spec.glossary) in prompt
    assert spec.example_task.strip() in prompt
    assert short_form(spec.example_extraction) in prompt
    assert body["response_format"]["type"] == "json_schema"
    # The record the service stores holds the messages exactly as sent and the raw answer.
    record = attempt.llm_calls[0]
    assert list(record.messages) == body["messages"]
    assert json.loads(record.raw_response or "") == answer_for(spec, suite, task)


# --- answers corrupted the way small models fail ---------------------------------------------


def _upper_names(answer: dict[str, Any]) -> dict[str, Any]:
    return {
        "objects": [{"name": o["name"].upper(), "type": o["type"].upper()}
                    for o in answer["objects"]],
        "init": [{**f, "predicate": f["predicate"].upper(), "args": [a.upper() for a in f["args"]]}
                 for f in answer["init"]],
        "goal": [{**f, "args": [f" {a.title()} " for a in f["args"]]} for f in answer["goal"]],
    }


def _untyped(answer: dict[str, Any]) -> dict[str, Any]:
    return {**answer, "objects": [{"name": o["name"]} for o in answer["objects"]]}


def _synonyms(answer: dict[str, Any]) -> dict[str, Any]:
    spelled = {"on-table": "on_table", "arm-empty": "armEmpty", "clear": "Clear"}
    return {**answer, "init": [{**f, "predicate": spelled.get(f["predicate"], f["predicate"])}
                               for f in answer["init"]]}


def _duplicated(answer: dict[str, Any]) -> dict[str, Any]:
    return {"objects": answer["objects"] * 2, "init": answer["init"] * 2,
            "goal": answer["goal"] * 2}


CORRUPTIONS: dict[str, tuple[Callable[[dict[str, Any]], dict[str, Any]], set[str]]] = {
    "wrong_case": (_upper_names, {"name_normalised"}),
    "missing_types": (_untyped, {"type_inferred"}),
    "predicate_synonyms": (_synonyms, {"predicate_normalised"}),
    "duplicated_facts": (_duplicated, {"duplicate_fact", "duplicate_object"}),
}


@pytest.mark.parametrize("corruption", sorted(CORRUPTIONS))
async def test_level1_repairs_small_model_mistakes_and_says_so(
    corruption: str, library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec, suite, task = _one_task(library, "blocksworld", "llmp/blocksworld", "p03")
    corrupt, expected = CORRUPTIONS[corruption]
    answer = answer_for(spec, suite, task)
    fake_llm.queue(Reply.json(corrupt(answer)))
    outcome = await run_task(bench_context(client), BenchJob(suite, spec, "fast"), task)
    assert outcome.status == SOLVED, outcome.message
    fake_llm.queue(Reply.json(corrupt(answer)))
    attempt = await fast(client, spec, task.text)
    assert attempt.succeeded
    assert expected <= codes(attempt), codes(attempt)
    assert attempt.extraction is not None
    assert set(attempt.extraction.init) == set(truth(suite, task).init)


async def test_redeclared_constants_are_dropped_and_reported(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec, suite, task = _one_task(library, "tyreworld", "llmp/tyreworld", "p01")
    assert spec.model.constants, "tyreworld declares wrench, jack and pump as constants"
    answer = answer_for(spec, suite, task)
    answer["objects"] += [{"name": name.capitalize(), "type": type_}
                          for name, type_ in spec.model.constants.items()]
    fake_llm.queue(Reply.json(answer))
    outcome = await run_task(bench_context(client), BenchJob(suite, spec, "fast"), task)
    assert outcome.status == SOLVED, outcome.message
    fake_llm.queue(Reply.json(answer))
    attempt = await fast(client, spec, task.text)
    redeclared = [d for d in attempt.diagnostics if d.code == "constant_redeclared"]
    assert {d.subject[0] for d in redeclared} == set(spec.model.constants)
    assert attempt.extraction is not None
    assert not {o.name for o in attempt.extraction.objects} & set(spec.model.constants)


async def test_what_level1_cannot_fix_is_reported_with_the_rest_repaired(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec, suite, task = _one_task(library, "blocksworld", "llmp/blocksworld", "p03")
    answer = _upper_names(_synonyms(answer_for(spec, suite, task)))
    answer["init"].append({"predicate": "levitating", "args": ["b1"]})
    fake_llm.queue(Reply.json(answer))
    attempt = await fast(client, spec, task.text)
    assert attempt.failure_reason is FailureReason.INVALID_EXTRACTION
    assert "levitating" in attempt.failure_message
    assert {"unknown_predicate", "name_normalised", "predicate_normalised"} <= codes(attempt)
    errors = [d for d in attempt.diagnostics if str(d.severity) == "error"]
    assert [d.code for d in errors] == ["unknown_predicate"]
    assert attempt.problem_pddl is None and attempt.solve is None
    fake_llm.queue(Reply.json(answer))
    outcome = await run_task(bench_context(client), BenchJob(suite, spec, "fast"), task)
    assert outcome.status == "invalid_extraction" and not outcome.valid


@pytest.mark.parametrize("junk", [
    Reply.text("I am sorry, I cannot help with planning tasks."),
    Reply.malformed(),
    Reply.json(["objects", "init", "goal"]),
])
async def test_junk_answers_are_extraction_errors(
    junk: Reply, library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    spec, _, task = _one_task(library, "blocksworld", "llmp/blocksworld", "p02")
    fake_llm.queue(junk)
    attempt = await fast(client, spec, task.text)
    assert attempt.failure_reason is FailureReason.EXTRACTION_ERROR
    assert attempt.failure_message
    assert attempt.llm_calls and attempt.llm_calls[0].raw_response == junk.content


async def test_an_unreachable_llm_is_an_extraction_error_not_a_crash(
    library: DomainLibrary,
) -> None:
    spec = _spec(library, "blocksworld")
    with FakeLLM() as dead:
        url = dead.url
    async with httpx.AsyncClient() as http:
        llm = LLMClient(LLMConfig(base_url=url, model="small", max_retries=0, timeout_s=2), http)
        attempt = await fast(llm, spec, "Put b1 on b2.")
    assert attempt.failure_reason is FailureReason.EXTRACTION_ERROR
    assert attempt.llm_calls[0].status_code is None


async def test_the_fast_path_says_when_it_first_waits(
    library: DomainLibrary, fake_llm: FakeLLM, client: LLMClient,
) -> None:
    """``on_waiting``: at the LLM request's send (long before the answer), and before the
    planner when the offline extractor needed no call."""
    spec, suite, task = _one_task(library, "blocksworld", "llmp/blocksworld", "p02")
    fake_llm.queue(Reply.json(answer_for(spec, suite, task), delay_s=0.5))
    loop = asyncio.get_running_loop()
    started = loop.time()
    fired: list[tuple[float, int]] = []

    def note() -> None:
        fired.append((loop.time() - started, len(fake_llm.completion_requests)))

    ctx = FastContext(llm=client, planner_slots=asyncio.Semaphore(2))
    attempt = await run_fast(ctx, spec, task.text, budget=BUDGET, on_waiting=note)
    assert attempt.succeeded, attempt.failure_message
    assert fired and fired[0][0] < 0.25  # the send, not the answer 0.5 s later

    fired.clear()
    offline = FastContext(llm=None, planner_slots=asyncio.Semaphore(2))
    _, _, p02 = _one_task(library, "blocksworld", "llmp/blocksworld", "p02")
    attempt = await run_fast(offline, spec, p02.text, budget=BUDGET, on_waiting=note)
    assert attempt.solve is not None  # the planner ran, after the one call
    assert len(fired) == 1 and fired[0][1] == 1  # no LLM request of its own
