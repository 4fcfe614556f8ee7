"""The paper's two LLM baselines, run with the fast model.

- ``llm-as-planner``: the model reads the domain (in words and PDDL) and the task and writes the
  plan itself; we only parse it.
- ``llm+p`` (LLM+P, Liu et al. 2023): the model writes the whole problem PDDL from the task and
  one worked example (the domain's example extraction rendered by our mapper); Fast Downward
  solves it on our domain. Its problem is held to the service's trust rules (grounding, a goal
  that already holds) before its plan counts, as any extractor's would be.

Either plan is judged on the ground truth by the runner, like every other system's.
"""

from __future__ import annotations

import asyncio
import re
from dataclasses import replace

from app.benchmark.suite import SuiteTask
from app.benchmark.systems import BenchContext, SystemRun
from app.llm.client import LLMClient
from app.llm.records import LLMCallRecord
from app.pipeline.observation import read_observation, task_source
from app.pipeline.prompts import llm_pddl_messages, llm_plan_messages, observation_for_prompt
from app.pipeline.records import FailureReason
from app.planning import (
    DomainSpec,
    Extraction,
    Outcome,
    PlanningError,
    Severity,
    check_extraction,
    ground_extraction,
    solve,
    to_problem_pddl,
)
from app.planning.model import Fact, ObjectDecl, PlanSyntaxError, parse_task, rename_problem_domain
from app.planning.validate import parse_plan

# ```pddl ... ``` or ``` ... ```: models wrap their answer in a fence even when told not to.
_FENCE = re.compile(r"```[\w+-]*[ \t]*\n?(.*?)```", re.DOTALL)
_STEP = re.compile(r"\([^()]*\)")

LLM_ERROR = "llm_error"
"""The baseline's LLM call failed (HTTP, timeout, empty answer)."""
NO_PLAN = "invalid_plan"
INVALID_PROBLEM = "invalid_problem_pddl"
"""The PDDL the model wrote does not parse (the planner's translator refused it)."""

_SOLVE_FAILURE = {
    Outcome.UNSOLVABLE: "unsolvable",
    Outcome.TIMEOUT: "planner_timeout",
    Outcome.MEMOUT: "planner_memout",
    Outcome.INVALID_INPUT: INVALID_PROBLEM,
    Outcome.CANCELLED: "cancelled",
}


def strip_code_fences(text: str) -> str:
    """Return the first fenced block's body, or the text itself when it has no fence."""
    match = _FENCE.search(text)
    return (match.group(1) if match else text).strip()


def plan_steps(text: str) -> tuple[str, ...]:
    """Read the steps of a model-written plan, tolerating fences, numbering and prose.

    Lines that hold ``(action args)`` groups give those groups; without any group the text is
    read as a plan as it is. Raises ``PlanSyntaxError`` when no plan can be read.
    """
    body = strip_code_fences(text)
    groups = [g for line in body.splitlines() for g in _STEP.findall(line.split(";", 1)[0])]
    return tuple(str(step) for step in parse_plan(groups if groups else body))


def example_problem_pddl(spec: DomainSpec) -> str | None:
    """The worked example as problem PDDL: what LLM+P's prompt shows next to the example task;
    None for a domain without a worked example."""
    if not spec.has_example:
        return None
    checked = check_extraction(spec.model, spec.example_extraction)
    return to_problem_pddl(spec.model, checked.extraction, problem_name="example")


def problem_facts(spec: DomainSpec, problem_pddl: str) -> Extraction:
    """The facts of a model-written problem, to score like an extraction: empty when it does
    not parse; a goal beyond a conjunction of literals gives no goal facts."""
    try:
        problem = parse_task(spec.pddl_text, problem_pddl).problem
    except PlanningError:
        return Extraction()
    return Extraction(
        objects=tuple(ObjectDecl(name, type_) for name, type_ in problem.objects.items()),
        init=tuple(Fact(a.predicate, a.args) for a in problem.init),
        goal=tuple(Fact(g.atom.predicate, g.atom.args, g.negated) for g in problem.goal or ()),
    )


def _require_llm(ctx: BenchContext) -> LLMClient:
    if ctx.llm is None:
        raise ValueError("this baseline needs the fast LLM (DUPLEX_FAST_LLM_BASE_URL)")
    return ctx.llm


def _call_failed(record: LLMCallRecord) -> SystemRun | None:
    if record.error is None and record.raw_response and record.raw_response.strip():
        return None
    return SystemRun(plan=None, failure=LLM_ERROR, message=record.error or "empty answer",
                     llm_calls=(record,), extraction_s=record.latency_s)


async def run_llm_as_planner(ctx: BenchContext, spec: DomainSpec, task: SuiteTask) -> SystemRun:
    llm = _require_llm(ctx)
    messages = llm_plan_messages(spec, task.text,
                                 observation_text=observation_for_prompt(task.observation))
    record = await llm.complete_text(messages)
    failed = _call_failed(record)
    if failed is not None:
        return replace(failed, system_used="llm-as-planner", extraction_s=0.0,
                       planning_s=record.latency_s)
    try:
        steps = plan_steps(record.raw_response or "")
    except PlanSyntaxError as exc:
        return SystemRun(plan=None, failure=NO_PLAN, message=str(exc),
                         system_used="llm-as-planner", llm_calls=(record,),
                         planning_s=record.latency_s)
    return SystemRun(plan=steps, system_used="llm-as-planner", llm_calls=(record,),
                     planning_s=record.latency_s)


def _untrusted(spec: DomainSpec, task: SuiteTask, facts: Extraction) -> tuple[str, str] | None:
    """The service's trust rules on a model-written problem: its objects grounded in the task,
    and a goal that already holds not taken on a fast model's word. (failure, message) or None."""
    source = task_source(task.text, read_observation(spec, task.observation))
    errors = [d.message for d in ground_extraction(spec, facts, source)
              if d.severity is Severity.ERROR]
    if errors:
        return str(FailureReason.UNGROUNDED_EXTRACTION), "; ".join(errors[:5])
    if facts.goal and facts.goal_holds_initially():
        return (str(FailureReason.GOAL_ALREADY_TRUE),
                "the problem's goal already holds in its initial state")
    return None


async def run_llm_plus_p(ctx: BenchContext, spec: DomainSpec, task: SuiteTask) -> SystemRun:
    llm = _require_llm(ctx)
    messages = llm_pddl_messages(spec, task.text, example_problem_pddl(spec),
                                 observation_text=observation_for_prompt(task.observation))
    record = await llm.complete_text(messages)
    failed = _call_failed(record)
    if failed is not None:
        return replace(failed, system_used="llm+p", extraction=Extraction())
    # The model may name the domain as it likes; we solve on ours (as the service does).
    problem = rename_problem_domain(strip_code_fences(record.raw_response or ""), spec.model.name)
    config = ctx.budget.config or spec.planner_config
    async with ctx.planner_slots:
        result = await asyncio.to_thread(solve, spec.pddl_text, problem, config=config,
                                         limits=ctx.budget.limits)
    facts = problem_facts(spec, problem)
    common = SystemRun(plan=None, system_used="llm+p", llm_calls=(record,),
                       extraction_s=record.latency_s, planning_s=result.planner_time_s,
                       extraction=facts)
    refused = _untrusted(spec, task, facts) if result.outcome is Outcome.SOLVED else None
    if refused is not None:
        return replace(common, failure=refused[0], message=refused[1])
    if result.outcome is not Outcome.SOLVED:
        return replace(common, failure=_SOLVE_FAILURE.get(result.outcome, "planner_error"),
                       message=result.message)
    return replace(common, plan=result.plan, problem_pddl=problem)
