"""Prompts for the fast extractor, the slow repairer and the two baselines.

Kept compact on purpose: the schema's text rendering with glossary meanings, one worked example
(where the domain has one), the task. The JSON Schema itself travels as ``response_format``
when the server supports it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from app.planning import Diagnostic, DomainSpec, Extraction
from app.planning.domains import schema_text
from app.planning.model import Fact
from app.planning.rules import SENTENCE_ACCOUNT

Message = dict[str, str]

EXTRACT_SYSTEM = (
    'Extract facts from a planning task; never plan. Answer with one JSON object {"objects", '
    '"init", "goal"} using only the types and predicates below. init: every fact true at the '
    "start (omit false ones); goal: what must hold at the end. Names: lower case, letters, "
    'digits, - and _. Short form below: "type: a" is {"name": "a", "type": "type"}; p(a, b) is '
    '{"predicate": "p", "args": ["a", "b"]}; not p(a) adds "negated": true.'
)


def _compact(extraction: Extraction) -> str:
    return json.dumps(extraction.to_json(), separators=(",", ":"))


def _fact_short(fact: Fact) -> str:
    atom = f"{fact.predicate}({', '.join(fact.args)})"
    return f"not {atom}" if fact.negated else atom


def short_form(extraction: Extraction) -> str:
    """The extraction in the prompt's short form: objects grouped by type, facts as p(a, b).

    Why not JSON: the worked example and the known facts are most of the prompt, and JSON spends
    about two tokens of punctuation on every name. The model still answers in JSON (the schema
    goes along as ``response_format`` or, without it, as an instruction added by the client).
    """
    by_type: dict[str, list[str]] = {}
    for obj in extraction.objects:
        by_type.setdefault(obj.type or "object", []).append(obj.name)
    lines = ["objects: " + "; ".join(f"{t}: {', '.join(names)}" for t, names in by_type.items())]
    lines.append("init: " + "; ".join(_fact_short(f) for f in extraction.init))
    if extraction.goal:
        lines.append("goal: " + "; ".join(_fact_short(f) for f in extraction.goal))
    return "\n".join(lines)


def extraction_messages(
    spec: DomainSpec, task: str, *, observation_text: str | None = None,
    known: Extraction | None = None,
) -> list[Message]:
    """Messages for the fast extractor: schema with glossary meanings, worked example, task.

    A domain without a worked example (drafted from its PDDL alone) gets a zero-shot prompt:
    the schema and the glossary, nothing else."""
    system = (
        f"{EXTRACT_SYSTEM}\n\nDomain '{spec.id}': {spec.description}\n"
        f"{schema_text(spec.model, spec.glossary)}"
    )
    if spec.has_example:
        system += (f"\n\nExample task:\n{spec.example_task.strip()}\nExample answer:\n"
                   f"{short_form(spec.example_extraction)}")
    user = f"Task:\n{task.strip()}"
    if observation_text:
        user += f"\n\nObservation:\n{observation_text.strip()}"
    if known is not None and (known.objects or known.init):
        user += (
            "\n\nAlready known (do not repeat these; add only what the task adds):\n"
            + short_form(known)
        )
    return [{"role": "system", "content": system}, {"role": "user", "content": user}]


GOAL_REREAD_SYSTEM = (
    "Re-read the goal of a planning task; never plan. Below are only the sentences that state "
    'what must hold at the end. Answer with one JSON object {"objects", "init", "goal"} using '
    "only the types and predicates below: objects: those the goal names; init: []; goal: every "
    "fact those sentences require, nothing else. Names: lower case, letters, digits, - and _."
)


def goal_reread_messages(spec: DomainSpec, goal_text: str) -> list[Message]:
    """Messages for the second model call that confirms a goal which already holds: the goal
    sentences alone (no worked example, no initial state it could copy the goal from)."""
    system = (f"{GOAL_REREAD_SYSTEM}\n\nDomain '{spec.id}': {spec.description}\n"
              f"{schema_text(spec.model, spec.glossary)}")
    return [{"role": "system", "content": system},
            {"role": "user", "content": f"Goal sentences:\n{goal_text.strip()}"}]


REPAIR_SYSTEM = (
    "You repair a fact extraction for a classical planner. The planner or the checker found the "
    "problems listed under Diagnostics. Revise the extraction so it states the task faithfully. "
    'Answer with ONE JSON object {"analysis": "<one or two sentences>", "extraction": {the '
    "whole revised extraction: objects, init, goal}} using only the types and predicates below."
)


def repair_messages(
    spec: DomainSpec, task: str, *, observation_text: str | None, extraction: Extraction | None,
    problem_pddl: str | None, diagnostics: Sequence[str],
) -> list[Message]:
    """Messages for the slow repairer: the task, the current state of things, what went wrong."""
    system = f"{REPAIR_SYSTEM}\n\nDomain '{spec.id}': {spec.description}\n" + schema_text(
        spec.model, spec.glossary
    )
    parts = [f"Task:\n{task.strip()}"]
    if observation_text:
        parts.append(f"Observation:\n{observation_text.strip()}")
    parts.append("Current extraction:\n" + (_compact(extraction) if extraction else "(none)"))
    if problem_pddl:
        parts.append(f"Current problem PDDL:\n{problem_pddl.strip()}")
    parts.append("Diagnostics:\n" + ("\n".join(f"- {d}" for d in diagnostics) or "- (none)"))
    return [{"role": "system", "content": system}, {"role": "user", "content": "\n\n".join(parts)}]


def diagnostics_in_words(diagnostics: Sequence[Diagnostic], limit: int = 20) -> list[str]:
    """One line per diagnostic, errors first, bounded for the prompt; the rules' account of
    each sentence they read is left out (a line a sentence would crowd out the findings)."""
    order = {"error": 0, "warning": 1, "info": 2}
    findings = [d for d in diagnostics if d.code not in SENTENCE_ACCOUNT]
    ranked = sorted(findings, key=lambda d: order.get(str(d.severity), 3))
    lines = [f"[{d.code}] {d.message}" for d in ranked[:limit]]
    if len(ranked) > limit:
        lines.append(f"... and {len(ranked) - limit} more")
    return lines


def observation_for_prompt(observation: Any) -> str | None:
    """The observation as the baselines read it: text as given, anything else as compact JSON."""
    if observation is None or observation == "" or observation == {}:
        return None
    if isinstance(observation, str):
        return observation.strip()
    return json.dumps(observation, separators=(",", ":"))


def _with_observation(task: str, observation_text: str | None) -> str:
    text = task.strip()
    return f"{text}\n\nObservation:\n{observation_text}" if observation_text else text


def llm_plan_messages(
    spec: DomainSpec, task: str, *, observation_text: str | None = None,
) -> list[Message]:
    """The LLM-as-planner baseline: the model gets the domain in words and PDDL, writes the plan."""
    actions = "\n".join(
        f"- {a.name}: {a.meaning} (written as ({a.name} " + " ".join(
            f"?{i}" for i in range(spec.model.actions[a.name].arity)) + "))"
        for a in spec.glossary.actions.values()
    )
    system = (
        "You are a planner. Given a domain and a task, write a plan: one action per line in PDDL "
        "notation, e.g. (action arg1 arg2), and nothing else.\n\n"
        f"Domain '{spec.id}': {spec.description}\nActions:\n{actions}\n\nDomain PDDL:\n"
        f"{spec.pddl_text.strip()}"
    )
    user = _with_observation(task, observation_text)
    return [{"role": "system", "content": system}, {"role": "user", "content": user}]


def llm_pddl_messages(
    spec: DomainSpec, task: str, example_problem: str | None, *,
    observation_text: str | None = None,
) -> list[Message]:
    """The LLM+P baseline: the model writes the whole problem PDDL from one worked example
    (``example_problem``; None for a domain without one: zero-shot)."""
    system = (
        "You translate a planning task into a PDDL problem for the given domain. Answer with the "
        "problem PDDL only.\n\nDomain PDDL:\n" + spec.pddl_text.strip()
    )
    example = (f"Example task:\n{spec.example_task.strip()}\nExample problem PDDL:\n"
               f"{example_problem.strip()}\n\n"
               if example_problem is not None and spec.has_example else "")
    user = f"{example}Task:\n{_with_observation(task, observation_text)}\nProblem PDDL:"
    return [{"role": "system", "content": system}, {"role": "user", "content": user}]
