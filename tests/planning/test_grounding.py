"""Level 2 grounding: an extraction names only what its task names, and all of it."""

from __future__ import annotations

import asyncio
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from app.benchmark.suite import load_suite
from app.config import BUILTIN_DOMAINS_DIR
from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.pipeline.evaluate import PlannerBudget, evaluate_extraction
from app.pipeline.fast import FastContext, run_fast
from app.pipeline.observation import read_observation, task_source
from app.pipeline.records import Attempt
from app.planning.check import check_extraction
from app.planning.domains.library import load_library
from app.planning.domains.spec import DomainSpec
from app.planning.downward.solve import SolverLimits
from app.planning.grounding import TaskSource, ground_extraction, with_text_names
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_task
from app.planning.render import GOAL_ALREADY_HOLDS
from app.planning.rules import extract_with_rules, text_names

BENCH = Path(__file__).resolve().parents[3] / "shared" / "bench"
SUITES = sorted(p for p in [*BENCH.glob("llmp/*"), BENCH / "visitall", *BENCH.glob("delta/*")]
                if p.is_dir() and p.name != "laundry")

BLOCKS_TEXT = ("You have 3 blocks. b1 is on the table. b2 is on the table. b3 is on top of b1. "
               "b2 is clear. b3 is clear. Your arm is empty. Your goal is to move the blocks. "
               "b1 should be on top of b2.")


@pytest.fixture(scope="module")
def library() -> dict[str, DomainSpec]:
    lib = load_library(BUILTIN_DOMAINS_DIR, validate=False)
    return dict(lib.builtin)


def _blocks(objects: list[str], init: list[tuple[str, ...]], goal: list[tuple[str, ...]]
            ) -> dict[str, Any]:
    return {
        "objects": [{"name": n, "type": "block"} for n in objects],
        "init": [{"predicate": f[0], "args": list(f[1:])} for f in init],
        "goal": [{"predicate": f[0], "args": list(f[1:])} for f in goal],
    }


GOOD_BLOCKS_INIT = [("on-table", "b1"), ("on-table", "b2"), ("on", "b3", "b1"), ("clear", "b2"),
                    ("clear", "b3"), ("arm-empty",)]
GOOD_BLOCKS = _blocks(["b1", "b2", "b3"], GOOD_BLOCKS_INIT, [("on", "b1", "b2")])


def _ground(spec: DomainSpec, raw: Any, text: str, observed: frozenset[str] = frozenset()
            ) -> tuple[Diagnostic, ...]:
    checked = check_extraction(spec.model, raw)
    return ground_extraction(spec, checked.extraction, TaskSource(text, observed),
                             renamed=checked.renamed)


def _errors(found: tuple[Diagnostic, ...]) -> dict[str, tuple[str, ...]]:
    return {d.code: d.subject for d in found if d.severity is Severity.ERROR}


@pytest.mark.skipif(not SUITES, reason="../shared/bench is not here")
@pytest.mark.parametrize("suite_dir", SUITES, ids=lambda p: p.name)
def test_every_ground_truth_is_grounded_in_its_own_text(
    library: dict[str, DomainSpec], suite_dir: Path
) -> None:
    """No false alarm: what the task really is must pass, on every shared task."""
    suite = load_suite(suite_dir)
    spec = next(s for s in library.values() if suite_dir.name in (s.id, *s.aliases))
    for task in suite.tasks:
        truth = Extraction.from_problem(parse_task(suite.domain_text, task.ground_truth).problem)
        observation = read_observation(spec, task.observation)
        checked = check_extraction(spec.model, truth)
        found = ground_extraction(spec, checked.extraction, task_source(task.text, observation),
                                  renamed=checked.renamed)
        assert not _errors(found), (task.id, _errors(found))


def _without(extraction: Extraction, name: str) -> Extraction:
    """``extraction`` less the object ``name`` and every fact about it."""
    return Extraction(
        objects=tuple(o for o in extraction.objects if o.name != name),
        init=tuple(f for f in extraction.init if name not in f.args),
        goal=tuple(f for f in extraction.goal if name not in f.args),
    )


@pytest.mark.skipif(not SUITES, reason="../shared/bench is not here")
@pytest.mark.parametrize("suite_dir", SUITES, ids=lambda p: p.name)
def test_names_read_beforehand_ground_alike(library: dict[str, DomainSpec], suite_dir: Path) -> None:
    """The fast path reads the text's names while its model answers, the rules with their own
    reading: grounding finds the same as when it reads them, faithful extraction or not."""
    suite = load_suite(suite_dir)
    spec = next(s for s in library.values() if suite_dir.name in (s.id, *s.aliases))
    for task in suite.tasks[:3]:
        truth = Extraction.from_problem(parse_task(suite.domain_text, task.ground_truth).problem)
        source = task_source(task.text, read_observation(spec, task.observation))
        read = with_text_names(spec, source)
        assert read.names == text_names(spec, source.text)
        assert read.names == extract_with_rules(spec, source.text).names
        last = truth.objects[-1]
        invented = replace(truth, objects=(*truth.objects, replace(last, name=f"{last.name}x9")))
        found_any = False
        for extraction in (truth, _without(truth, truth.objects[0].name), invented):
            checked = check_extraction(spec.model, extraction.to_json())
            findings = ground_extraction(spec, checked.extraction, source, renamed=checked.renamed)
            found_any = found_any or bool(findings)
            assert ground_extraction(spec, checked.extraction, read,
                                     renamed=checked.renamed) == findings, task.id
        assert found_any, task.id


def test_a_faithful_extraction_has_no_grounding_finding(library: dict[str, DomainSpec]) -> None:
    assert _ground(library["blocksworld"], GOOD_BLOCKS, BLOCKS_TEXT) == ()


def test_an_invented_object_is_an_error_naming_it(library: dict[str, DomainSpec]) -> None:
    raw = _blocks(["b1", "b2", "b3", "b1_b2_b3"],
                  [("on-table", "b1"), ("holding", "b1_b2_b3")], [("on-table", "b1_b2_b3")])
    errors = _errors(_ground(library["blocksworld"], raw, BLOCKS_TEXT))
    assert errors["ungrounded_object"] == ("b1_b2_b3",)


def test_an_object_named_like_a_predicate_is_refused(library: dict[str, DomainSpec]) -> None:
    text = ("You control 1 robot, each robot has a left gripper and a right gripper. There are "
            "2 rooms and 1 ball. robot1 is in room1. ball1 is in room1. Your goal is that ball1 "
            "is in room2.")
    raw = {"objects": [{"name": "at-robby", "type": "room"}, {"name": "room1", "type": "room"}],
           "init": [], "goal": [{"predicate": "at-robby", "args": ["robot1", "at-robby"]}]}
    errors = _errors(_ground(library["grippers"], raw, text))
    assert errors["object_named_like_domain_word"] == ("at-robby",)


def test_a_goal_object_left_out_is_an_error_an_initial_one_a_warning(
    library: dict[str, DomainSpec]
) -> None:
    spec = library["blocksworld"]
    text = BLOCKS_TEXT + " b4 should be on top of b1."
    raw = _blocks(["b1", "b2", "b3"], [("on-table", "b1"), ("arm-empty",)], [("on", "b1", "b2")])
    found = _ground(spec, raw, text)
    assert _errors(found) == {"goal_object_missing": ("b4",)}
    text = "b5 is on the table. " + BLOCKS_TEXT
    found = _ground(spec, GOOD_BLOCKS, text)
    assert not _errors(found)
    assert [(d.code, d.subject) for d in found] == [("object_missing", ("b5",))]


def test_names_differing_in_case_and_separators_are_grounded(
    library: dict[str, DomainSpec]
) -> None:
    text = ("Block One is on the table. Block One is clear. The arm is empty. "
            "Your goal is that Block One is held.")
    raw = _blocks(["block-one"], [("on-table", "block-one")], [("holding", "block-one")])
    assert not _errors(_ground(library["blocksworld"], raw, text))


def test_counted_objects_take_the_names_their_count_gives(library: dict[str, DomainSpec]) -> None:
    spec = library["barman"]
    text = (BENCH / "llmp" / "barman" / "p01.nl").read_text() if BENCH.is_dir() else (
        "You have 1 shaker with 3 levels, 4 shot glasses, 3 dispensers for 3 ingredients. "
        "shot1 contains cocktail1.")
    truth = spec.example_extraction.to_json()
    truth["objects"] = [*truth["objects"], {"name": "shot4", "type": "shot"},
                        {"name": "shot5", "type": "shot"}]
    errors = _errors(_ground(spec, truth, text))
    # "4 shot glasses": shot4 is one of them, shot5 is not.
    assert "shot5" in errors.get("ungrounded_object", ())
    assert "shot4" not in errors.get("ungrounded_object", ())


def test_number_objects_are_named_by_the_texts_numbers(library: dict[str, DomainSpec]) -> None:
    spec = library["termes"]
    text = ("The robot is at pos-0-0. The depot for new blocks is at pos-0-0. The maximum height "
            "of blocks is 2. Your goal is to build blocks so that the height at pos-0-1 is 2.")
    raw = {"objects": [{"name": n, "type": "numb"} for n in ("n0", "n1", "n2", "n3")]
           + [{"name": p, "type": "position"} for p in ("pos-0-0", "pos-0-1")],
           "init": [{"predicate": "at", "args": ["pos-0-0"]}],
           "goal": [{"predicate": "height", "args": ["pos-0-1", "n2"]}]}
    errors = _errors(_ground(spec, raw, text))
    assert errors == {"ungrounded_object": ("n3",)}


def test_objects_a_structured_observation_states_are_grounded(
    library: dict[str, DomainSpec]
) -> None:
    raw = _blocks(["b1", "b2", "b9"], [("on-table", "b9")], [("on", "b1", "b2")])
    spec = library["blocksworld"]
    assert "ungrounded_object" in _errors(_ground(spec, raw, BLOCKS_TEXT))
    assert "ungrounded_object" not in _errors(
        _ground(spec, raw, BLOCKS_TEXT, observed=frozenset({"b9"})))


# --- the goal that already holds ------------------------------------------------------------

GOAL_IS_INIT = _blocks(["b1", "b2", "b3"], GOOD_BLOCKS_INIT, [("on", "b3", "b1")])


def _evaluate(spec: DomainSpec, raw: Any, *, extractor: Extractor, system: System = System.FAST,
              kind: RoundKind = RoundKind.FAST) -> Attempt:
    start = Attempt(system=system, round=0, kind=kind, extractor=extractor)
    return evaluate_extraction(spec, start, raw, source=TaskSource(BLOCKS_TEXT),
                               budget=PlannerBudget(limits=SolverLimits(time_limit_s=20)))


def test_a_fast_models_goal_that_already_holds_waits_for_confirmation(
    library: dict[str, DomainSpec]
) -> None:
    attempt = _evaluate(library["blocksworld"], GOAL_IS_INIT, extractor=Extractor.LLM)
    assert attempt.failure_reason is FailureReason.GOAL_ALREADY_TRUE
    assert not attempt.succeeded and attempt.solve is None
    assert attempt.problem_pddl is not None  # stored as a revision for the repair prompt
    assert "goal_already_true" in [d.code for d in attempt.diagnostics]


def test_a_slow_models_revision_confirms_a_goal_that_already_holds(
    library: dict[str, DomainSpec]
) -> None:
    attempt = _evaluate(library["blocksworld"], GOAL_IS_INIT, extractor=Extractor.LLM, system=System.SLOW,
                        kind=RoundKind.LLM_REPAIR)
    assert attempt.succeeded and attempt.plan == ()
    assert attempt.plan_words == (GOAL_ALREADY_HOLDS,)
    # A deterministic repair of a model's extraction is no confirmation.
    attempt = _evaluate(library["blocksworld"], GOAL_IS_INIT, extractor=Extractor.REPAIR,
                        system=System.SLOW, kind=RoundKind.DETERMINISTIC_REPAIR)
    assert attempt.failure_reason is FailureReason.GOAL_ALREADY_TRUE


def test_an_ungrounded_extraction_is_never_planned(library: dict[str, DomainSpec]) -> None:
    raw = _blocks(["b1", "b2", "b3", "b7"], GOOD_BLOCKS_INIT, [("on", "b7", "b2")])
    attempt = _evaluate(library["blocksworld"], raw, extractor=Extractor.LLM)
    assert attempt.failure_reason is FailureReason.UNGROUNDED_EXTRACTION
    assert attempt.solve is None and "'b7'" in attempt.failure_message


# --- the first case: termes read by the rules -------------------------------------------


@pytest.mark.skipif(not (BENCH / "llmp" / "termes").is_dir(), reason="../shared/bench is not here")
async def test_no_termes_task_is_a_success_when_its_goal_sentence_is_not_read(
    library: dict[str, DomainSpec]
) -> None:
    """The rules used to read only "You cannot have an unplaced block at the end", a goal that
    already holds, and answer every termes task with the empty plan. They read the heights now;
    a goal worded past the glossary ("the tower at") must still fail, not plan for the rest."""
    ctx = FastContext(llm=None, planner_slots=asyncio.Semaphore(2))
    suite = load_suite(BENCH / "llmp" / "termes")
    for task in suite.tasks:
        text = task.text.replace("the height at", "the tower at")
        assert text != task.text, task.id
        attempt = await run_fast(ctx, library["termes"], text,
                                 budget=PlannerBudget(limits=SolverLimits(time_limit_s=20)))
        assert not attempt.succeeded, task.id
        assert attempt.failure_reason is FailureReason.INVALID_EXTRACTION, task.id
        assert "unread_goal_sentence" in [d.code for d in attempt.diagnostics], task.id
