"""The fast system: extract (small LLM or the offline rules) → Level 1 → map → solve → validate.

Runs inside an HTTP request, so its planner budget is short. The result is one ``Attempt``
holding every step's record; on failure it carries the typed reason and the diagnostics that
the slow system starts from.
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from app.llm.client import LLMClient
from app.pipeline.evaluate import PlannerBudget, evaluate_extraction
from app.pipeline.observation import (
    Observation,
    read_observation,
    task_source,
    with_observation,
)
from app.pipeline.prompts import extraction_messages
from app.pipeline.records import Attempt, FailureReason, System
from app.planning.diagnostics import Diagnostic
from app.planning.domain_spec import DomainSpec
from app.planning.errors import PlanningError
from app.planning.grounding import TaskSource
from app.planning.rules_extractor import extract_with_rules
from app.planning.schema import extraction_schema


@dataclass(frozen=True)
class FastContext:
    llm: LLMClient | None
    """None: the offline rule-based extractor."""
    planner_slots: asyncio.Semaphore
    """Bounds concurrent planner runs to the cores."""


async def run_planner_step(
    ctx_slots: asyncio.Semaphore, spec: DomainSpec, attempt: Attempt, raw: Any, *,
    source: TaskSource, budget: PlannerBudget, cancel: threading.Event | None,
) -> Attempt:
    """Evaluate an extraction (grounded in ``source``) in a worker thread under the planner
    semaphore."""
    async with ctx_slots:
        return await asyncio.to_thread(
            evaluate_extraction, spec, attempt, raw, source=source, budget=budget, cancel=cancel
        )


async def extract(
    ctx: FastContext, spec: DomainSpec, task: str, observation: Observation, *,
    on_waiting: Callable[[], None] | None = None,
) -> tuple[Attempt, Any]:
    """Run the fast extractor. Returns the attempt so far and the raw extraction (or None).
    ``on_waiting``: as ``LLMClient.complete_json``'s."""
    started = time.perf_counter()
    if ctx.llm is None:
        text = task if not observation.text else f"{task}\n{observation.text}"
        result = extract_with_rules(spec, text)
        attempt = Attempt(
            system=System.FAST, round=0, kind="fast", extractor="rules",
            diagnostics=result.diagnostics,
            timings={"extract_s": time.perf_counter() - started},
        )
        return attempt, with_observation(result.extraction, observation)
    messages = extraction_messages(
        spec, task, observation_text=observation.text, known=observation.facts
    )
    # The answer lists what the task and the observation's text say: their size bounds it.
    read_chars = len(task) + len(observation.text or "")
    record = await ctx.llm.complete_json(messages, schema=extraction_schema(spec.model),
                                         on_waiting=on_waiting, task_chars=read_chars)
    attempt = Attempt(
        system=System.FAST, round=0, kind="fast", extractor="llm", model=record.model,
        llm_calls=(record,), timings={"extract_s": time.perf_counter() - started},
    )
    if record.parsed is None:
        reason = record.error or record.parse_error or "the model returned no JSON"
        return replace(
            attempt, failure_reason=FailureReason.EXTRACTION_ERROR, failure_message=reason,
            diagnostics=(Diagnostic(1, "llm_no_extraction", reason),),
        ), None
    return attempt, with_observation(record.parsed, observation)


async def run_fast(
    ctx: FastContext, spec: DomainSpec, task: str, observation: Any = None, *,
    budget: PlannerBudget, cancel: threading.Event | None = None,
    on_waiting: Callable[[], None] | None = None,
) -> Attempt:
    """The whole fast path for one task. ``on_waiting`` is called (maybe more than once) when
    the path first waits on something slow: its LLM request is sent, or the planner starts.
    Work competing for the event loop can start then without delaying the LLM request."""
    try:
        known = read_observation(spec, observation)
    except PlanningError as exc:
        return Attempt(
            system=System.FAST, round=0, kind="fast", extractor="observation",
            failure_reason=FailureReason.EXTRACTION_ERROR, failure_message=str(exc),
            diagnostics=(Diagnostic(1, "invalid_observation", str(exc)),),
        )
    attempt, raw = await extract(ctx, spec, task, known, on_waiting=on_waiting)
    if attempt.failure_reason is not None:
        return attempt
    if on_waiting is not None:
        on_waiting()
    return await run_planner_step(ctx.planner_slots, spec, attempt, raw,
                                  source=task_source(task, known), budget=budget, cancel=cancel)
