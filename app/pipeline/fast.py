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
from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.pipeline.evaluate import PlannerBudget, evaluate_extraction
from app.pipeline.observation import (
    Observation,
    read_observation,
    task_source,
    with_observation,
)
from app.pipeline.prompts import extraction_messages
from app.pipeline.records import Attempt, ended, now
from app.pipeline.second_reading import RulesReading, read_with_rules, reread_goal
from app.pipeline.slots import BusyCount, NoPlannerSlotError, planner_slot
from app.pipeline.timeouts import timeout_message
from app.planning import (
    Diagnostic,
    DomainSpec,
    PlanningError,
    RulesResult,
    SecondReading,
    Severity,
    TaskSource,
    extract_with_rules,
)
from app.planning.domains import extraction_schema

MIN_PLANNER_S = 0.01
"""What the planner gets when a slot came free just as the budget ran out: it then times out,
which is the truthful outcome (``SolverLimits`` needs a positive limit)."""


@dataclass(frozen=True)
class FastContext:
    llm: LLMClient | None
    """None: the offline rule-based extractor."""
    planner_slots: asyncio.Semaphore
    """Bounds concurrent planner runs to the cores."""


async def first_of(waiting: asyncio.Event, work: asyncio.Future[Any]) -> None:
    """Return once ``waiting`` is set or ``work`` has ended, whichever comes first."""
    waiter = asyncio.ensure_future(waiting.wait())
    try:
        await asyncio.wait((waiter, work), return_when=asyncio.FIRST_COMPLETED)
    finally:
        waiter.cancel()


async def run_planner_step(
    planner_slots: asyncio.Semaphore, spec: DomainSpec, attempt: Attempt, raw: Any, *,
    source: TaskSource, budget: PlannerBudget, cancel: threading.Event | None,
    bounded_wait: bool = False, refused: BusyCount | None = None,
    on_slot: Callable[[], None] | None = None, reading: SecondReading | None = None,
    goal_confirmed: bool = False,
) -> Attempt:
    """Evaluate an extraction (grounded in ``source``) in a worker thread under the planner
    semaphore. ``bounded_wait``: the wait for a slot is part of the planner's time limit (a
    request's budget), and past it ``NoPlannerSlotError`` is raised (counted on ``refused``, as
    ``planner_slot``'s); else it is unbounded.
    ``on_slot`` is called once a slot is held. ``reading``, ``goal_confirmed``: as
    ``evaluate_extraction``'s."""
    limit = budget.limits.time_limit_s
    # An attempt that had no extraction step of its own (a replan) starts with its planning.
    attempt = attempt if attempt.started_at is not None else replace(attempt, started_at=now())
    async with planner_slot(planner_slots, within_s=limit if bounded_wait else None,
                            refused=refused) as waited:
        if bounded_wait and waited > 0:
            left = max(limit - waited, MIN_PLANNER_S)
            budget = replace(budget, limits=replace(budget.limits, time_limit_s=left))
        if on_slot is not None:
            on_slot()
        return ended(await asyncio.to_thread(
            evaluate_extraction, spec, attempt, raw, source=source, budget=budget, cancel=cancel,
            reading=reading, goal_confirmed=goal_confirmed,
        ))


def _read_with_rules(spec: DomainSpec, task: str, observation: Observation
                     ) -> tuple[RulesResult, Any]:
    text = task if not observation.text else f"{task}\n{observation.text}"
    result = extract_with_rules(spec, text, known=observation.facts)
    return result, with_observation(result.extraction, observation)


@dataclass(frozen=True)
class Extracted:
    """The fast extractor's attempt so far and its raw extraction (None when it failed)."""

    attempt: Attempt
    raw: Any
    names: frozenset[str] | None = None
    """The object names the rules found in the text (grounding reuses them); None for a model."""


async def extract(
    ctx: FastContext, spec: DomainSpec, task: str, observation: Observation, *,
    on_waiting: Callable[[], None] | None = None,
) -> Extracted:
    """Run the fast extractor. ``on_waiting``: as ``LLMClient.complete_json``'s."""
    started = time.perf_counter()
    started_at = now()
    if ctx.llm is None:
        # The rules read the whole text, CPU-bound: not on the event loop, which every request
        # shares.
        result, raw = await asyncio.to_thread(_read_with_rules, spec, task, observation)
        attempt = Attempt(
            system=System.FAST, round=0, kind=RoundKind.FAST, extractor=Extractor.RULES,
            diagnostics=result.diagnostics,
            timings={"extract_s": time.perf_counter() - started}, started_at=started_at,
        )
        return Extracted(attempt, raw, result.names)
    messages = extraction_messages(
        spec, task, observation_text=observation.text, known=observation.facts
    )
    # The answer lists what the task and the observation's text say: their size bounds it.
    read_chars = len(task) + len(observation.text or "")
    record = await ctx.llm.complete_json(messages, schema=extraction_schema(spec.model),
                                         on_waiting=on_waiting, task_chars=read_chars)
    attempt = Attempt(
        system=System.FAST, round=0, kind=RoundKind.FAST, extractor=Extractor.LLM, model=record.model,
        llm_calls=(record,), timings={"extract_s": time.perf_counter() - started},
        started_at=started_at,
    )
    timed_out = timeout_message(record, ctx.llm.config, model="fast")
    if timed_out is not None:
        # A model that may answer given more time gave no bad answer: its own reason says so.
        return Extracted(ended(replace(
            attempt, failure_reason=FailureReason.LLM_TIMEOUT, failure_message=timed_out,
            diagnostics=(Diagnostic(1, "llm_timeout", timed_out),),
        )), None)
    if record.parsed is None:
        reason = record.error or record.parse_error or "the model returned no JSON"
        return Extracted(ended(replace(
            attempt, failure_reason=FailureReason.EXTRACTION_ERROR, failure_message=reason,
            diagnostics=(Diagnostic(1, "llm_no_extraction", reason),),
        )), None)
    if observation.facts is None:
        return Extracted(attempt, record.parsed)
    # A scene graph is pruned to the goal here: work in proportion to the graph.
    return Extracted(attempt, await asyncio.to_thread(with_observation, record.parsed, observation))


async def run_fast(
    ctx: FastContext, spec: DomainSpec, task: str, observation: Any = None, *,
    budget: PlannerBudget, cancel: threading.Event | None = None,
    on_waiting: Callable[[], None] | None = None, bounded_wait: bool = False,
    refused: BusyCount | None = None,
) -> Attempt:
    """The whole fast path for one task. ``on_waiting`` is called (maybe more than once) when
    the path first waits on something slow: its LLM request is sent, or it holds a planner
    slot. Work competing for the event loop can start then without delaying the LLM request.

    ``bounded_wait``: the wait for a planner slot is part of the planner budget. Past it, a
    path that has not yet called ``on_waiting`` raises ``NoPlannerSlotError`` (nothing can have
    been started for it); one that has (its LLM request went out) returns its extraction checked
    and mapped but not planned, failed as a planner timeout, for the slow system to plan; only
    the first is counted on ``refused``."""
    said = False

    def say_waiting() -> None:
        nonlocal said
        said = True
        if on_waiting is not None:
            on_waiting()

    try:
        # A large scene graph takes a while to read: off the event loop (none needs no thread).
        known = (Observation() if observation is None
                 else await asyncio.to_thread(read_observation, spec, observation))
    except PlanningError as exc:
        return Attempt(
            system=System.FAST, round=0, kind=RoundKind.FAST, extractor=Extractor.OBSERVATION,
            failure_reason=FailureReason.EXTRACTION_ERROR, failure_message=str(exc),
            diagnostics=(Diagnostic(1, "invalid_observation", str(exc)),),
        )
    source = task_source(task, known)
    reading: asyncio.Future[RulesReading] | None = None
    second: SecondReading | None = None

    def model_asked() -> None:
        nonlocal reading
        if reading is None:
            # Grounding needs the names the text gives, and the model's answer is held against
            # the rules' reading: both come from one read, done while the model answers.
            reading = asyncio.ensure_future(asyncio.to_thread(read_with_rules, spec, task, known))
            reading.add_done_callback(_retrieved)
        say_waiting()

    try:
        extracted = await extract(ctx, spec, task, known, on_waiting=model_asked)
        attempt, raw = extracted.attempt, extracted.raw
        if attempt.failure_reason is not None:
            return attempt
        if extracted.names is not None:
            source = replace(source, names=extracted.names)
        elif reading is not None:
            read = await reading
            source, second = replace(source, names=read.names), read.reading
    finally:
        if reading is not None and not reading.done():
            reading.cancel()  # the thread finishes its read; nothing waits for it
    try:
        attempt = await run_planner_step(ctx.planner_slots, spec, attempt, raw, source=source,
                                         budget=budget, cancel=cancel, bounded_wait=bounded_wait,
                                         refused=None if said else refused,
                                         on_slot=say_waiting, reading=second)
    except NoPlannerSlotError as exc:
        if not said:
            raise
        return await asyncio.to_thread(_unplanned, spec, attempt, raw, source, budget, exc, second)
    if (attempt.failure_reason is FailureReason.GOAL_ALREADY_TRUE and ctx.llm is not None
            and attempt.extraction is not None and (second is None or not second.goal_complete)):
        return await _confirm_goal(ctx, spec, task, attempt, raw, source=source, budget=budget,
                                   cancel=cancel, reading=second)
    return attempt


async def _confirm_goal(ctx: FastContext, spec: DomainSpec, task: str, attempt: Attempt,
                        raw: Any, *, source: TaskSource, budget: PlannerBudget,
                        cancel: threading.Event | None, reading: SecondReading | None) -> Attempt:
    """A model's goal that already holds, where the offline reader could not read the goal:
    answered with the empty plan only if a second call on the goal sentences alone gives the
    same goal; else the refusal stands, with the second call and why it did not confirm."""
    assert ctx.llm is not None and attempt.extraction is not None
    reread = await reread_goal(ctx.llm, spec, task, attempt.extraction)
    if reread is None:
        return attempt
    calls = (*attempt.llm_calls, reread.record)
    if not reread.confirmed:
        note = Diagnostic(2, "goal_not_confirmed",
                          f"a second reading of the goal sentences did not confirm it: {reread.why}",
                          Severity.WARNING)
        return replace(attempt, llm_calls=calls, diagnostics=(*attempt.diagnostics, note))
    first = replace(attempt, raw_extraction=None, extraction=None, problem_pddl=None,
                    diagnostics=(), failure_reason=None, failure_message="", corroboration=None)
    again = await run_planner_step(ctx.planner_slots, spec, first, raw, source=source,
                                   budget=budget, cancel=cancel, reading=reading,
                                   goal_confirmed=True)
    return replace(again, llm_calls=calls)


def _retrieved(future: asyncio.Future[Any]) -> None:
    """Mark a future's exception as seen: a read nobody waits for any more may fail quietly."""
    if not future.cancelled():
        future.exception()


def _unplanned(spec: DomainSpec, attempt: Attempt, raw: Any, source: TaskSource,
               budget: PlannerBudget, busy: NoPlannerSlotError,
               reading: SecondReading | None) -> Attempt:
    """The attempt's extraction checked, grounded and mapped, and failed as a planner timeout
    because no planner slot came free (the slow system re-plans it with its own budget)."""
    stop = threading.Event()
    stop.set()  # evaluate_extraction stops right before the planner
    checked = evaluate_extraction(spec, attempt, raw, source=source, budget=budget, cancel=stop,
                                  reading=reading)
    if checked.failure_reason is not FailureReason.CANCELLED:
        return checked
    message = (f"{busy}, the request's planner budget: the problem is well-formed and was not "
               "planned")
    return replace(
        checked, failure_reason=FailureReason.PLANNER_TIMEOUT, failure_message=message,
        diagnostics=(*checked.diagnostics,
                     Diagnostic(3, "planner_busy", message, Severity.WARNING)),
    )
