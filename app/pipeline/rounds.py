"""One round of the slow system: what a job's stored history says (``load_history``), and
running a round of a given kind on it (``run_round``). Nothing here stores or holds a lease:
``app.pipeline.slow`` does that around it.
"""

from __future__ import annotations

import asyncio
import threading
from dataclasses import dataclass, replace
from typing import Any

from sqlalchemy.ext.asyncio import AsyncSession

from app.db import repo
from app.db.models import Job
from app.llm.client import LLMClient
from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import run_planner_step
from app.pipeline.observation import (
    Observation,
    read_observation,
    task_source,
    with_observation,
)
from app.pipeline.policy import FailedAttempt, JobState, RoundOutcome, repair_kinds
from app.pipeline.prompts import diagnostics_in_words, repair_messages
from app.pipeline.records import Attempt, ended, now
from app.pipeline.second_reading import read_with_rules
from app.pipeline.timeouts import timeout_message
from app.planning import (
    Diagnostic,
    DomainSpec,
    Extraction,
    PlanningError,
    Severity,
    SolverLimits,
    check_extraction,
    to_problem_pddl,
)
from app.planning.domains import extraction_schema


@dataclass(frozen=True)
class LastAttempt:
    """What a round goes on from: the job's last attempt that got as far as an extraction (else
    its very last one)."""

    stored_extraction: Any
    """Its Level-1-checked extraction, as stored (JSON; None where it got none)."""
    extraction: Extraction | None
    """The same, read back; None where there is none or it no longer reads."""
    diagnostics: tuple[Diagnostic, ...]
    """All its diagnostics, for the repair prompt."""
    problem_pddl: str | None
    """The problem it was mapped to, if any."""


@dataclass(frozen=True)
class History:
    """What the job's stored history says: where to go on from."""

    spec: DomainSpec
    job: Job
    observation: Observation
    decision: JobState
    """What the policy reads of it (``app.pipeline.policy.decide``)."""
    last: LastAttempt | None
    """None: the job has no attempt."""
    last_revision_id: str | None
    planned: frozenset[str]
    """The sha256 of every problem the planner already ran on for this job."""

    @property
    def slow_rounds(self) -> int:
        return self.decision.slow_rounds


async def load_history(session: AsyncSession, job: Job, spec: DomainSpec, *, max_rounds: int,
                       slow_model: bool) -> History:
    attempts = await repo.list_attempts(session, job.id)
    revisions = await repo.list_revisions(session, job_id=job.id)
    last = attempts[-1] if attempts else None
    # The prompt works from the last attempt that got as far as an extraction; the stop rules
    # look at the very last one.
    basis = next((a for a in reversed(attempts) if a.checked_extraction), last)
    last_attempt = None
    failed = FailedAttempt(None)
    if last is not None and basis is not None:
        diagnostics = tuple(Diagnostic(d.level, d.code, d.message, Severity(d.severity),
                                       tuple(d.subject or ()), tuple(d.suggest or ()))
                            for d in basis.diagnostics)
        extraction = _extraction(basis.checked_extraction)
        last_attempt = LastAttempt(
            stored_extraction=basis.checked_extraction, extraction=extraction,
            diagnostics=diagnostics,
            problem_pddl=next((r.pddl for r in revisions if r.id == basis.revision_id), None))
        failed = FailedAttempt(
            last.failure_reason, extraction, basis.extraction,
            tuple(d for d in diagnostics if d.severity is Severity.ERROR))
    try:
        observation = read_observation(spec, job.observation)
    except PlanningError:
        observation = Observation()
    return History(
        spec=spec, job=job, observation=observation, last=last_attempt,
        decision=JobState(
            model=spec.model, last=failed,
            last_message=last.failure_message if last is not None else None,
            slow_rounds=sum(1 for a in attempts if a.system == System.SLOW),
            max_rounds=max_rounds, kinds_done=repair_kinds(a.kind for a in attempts),
            slow_model=slow_model,
            rounds=tuple(RoundOutcome(a.round, a.failure_reason,
                                      a.failure_message or "", a.kind is RoundKind.LLM_REPAIR)
                         for a in attempts if a.system == System.SLOW)),
        last_revision_id=revisions[-1].id if revisions else None,
        # A revision mapped but never planned (a goal that already held, awaiting the slow
        # model's confirmation; a cancelled round) is no repeat of planning work.
        planned=frozenset(r.sha256 for r in revisions if r.id in {
            a.revision_id for a in attempts if a.planner_outcome is not None}),
    )


def _extraction(stored: Any) -> Extraction | None:
    try:
        return None if not stored else Extraction.from_json(stored)
    except PlanningError:
        return None


def _repair_schema(spec: DomainSpec) -> dict[str, Any]:
    return {
        "type": "object",
        "properties": {
            "analysis": {"type": "string", "maxLength": 2000},
            "extraction": extraction_schema(spec.model),
        },
        "required": ["analysis", "extraction"],
        "additionalProperties": False,
    }


async def _llm_round(llm: LLMClient, history: History, attempt: Attempt) -> tuple[Attempt, Any]:
    last = history.last
    messages = repair_messages(
        history.spec, history.job.task, observation_text=history.observation.text,
        extraction=last.extraction if last else None,
        problem_pddl=last.problem_pddl if last else None,
        diagnostics=diagnostics_in_words(last.diagnostics if last else ()),
    )
    record = await llm.complete_json(messages, schema=_repair_schema(history.spec),
                                     schema_name="repair")
    attempt = replace(attempt, llm_calls=(record,), model=record.model)
    timed_out = timeout_message(record, llm.config, model="slow")
    if timed_out is not None:
        # Its own reason: the fix is more time (the setting named), not a better model.
        return replace(attempt, failure_reason=FailureReason.LLM_TIMEOUT,
                       failure_message=timed_out,
                       diagnostics=(Diagnostic(2, "repair_llm_timeout", timed_out),)), None
    if record.transient and record.parsed is None:
        # Stored like any round (the call is part of the history, and the round count bounds
        # a model that keeps timing out); the caller then defers the next round.
        reason = record.error or "the slow model is unavailable"
        return replace(attempt, failure_reason=FailureReason.SLOW_LLM_ERROR,
                       failure_message=reason,
                       diagnostics=(Diagnostic(2, "repair_llm_unavailable", reason),)), None
    parsed = record.parsed
    if not isinstance(parsed, dict) or not isinstance(parsed.get("extraction"), dict):
        reason = record.error or record.parse_error or (
            "the answer has no 'extraction' object")
        return replace(attempt, failure_reason=FailureReason.SLOW_LLM_ERROR,
                       failure_message=reason,
                       diagnostics=(Diagnostic(2, "repair_unusable", reason),)), None
    return attempt, with_observation(parsed["extraction"], history.observation)


_EXTRACTORS = {RoundKind.REPLAN: Extractor.STORED, RoundKind.DETERMINISTIC_REPAIR: Extractor.REPAIR,
               RoundKind.LLM_REPAIR: Extractor.LLM}


async def run_round(history: History, kind: RoundKind, *, llm: LLMClient | None,
                    planner_slots: asyncio.Semaphore, planner_limits: SolverLimits,
                    cancel: threading.Event) -> Attempt:
    """Run one round of the given kind and return its attempt (not yet stored)."""
    attempt = Attempt(system=System.SLOW, round=history.slow_rounds + 1, kind=kind,
                      extractor=_EXTRACTORS[kind], started_at=now())
    # A re-plan is for a problem the fast config could not finish: the domain's portfolio gets
    # the slow budget (floortile p04-p10: perf/README.md).
    budget = PlannerBudget(limits=planner_limits,
                           config=history.spec.replan_portfolio if kind is RoundKind.REPLAN else None)
    raw: Any
    if kind is RoundKind.LLM_REPAIR:
        if llm is None:
            raise ValueError("an llm_repair round needs the slow model")
        attempt, raw = await _llm_round(llm, history, attempt)
        if raw is None:
            return ended(attempt)
    else:
        raw = history.last.stored_extraction if history.last else None
    # The replan plans the same problem again on purpose, with the slow system's budget.
    repeat = (None if kind is RoundKind.REPLAN
              else await asyncio.to_thread(_repeated, history, attempt, raw))
    if repeat is not None:
        return ended(repeat)
    # Held against the offline reading like the fast model's answer (ms: read per round).
    reading = await asyncio.to_thread(read_with_rules, history.spec, history.job.task,
                                      history.observation)
    source = replace(task_source(history.job.task, history.observation), names=reading.names)
    return await run_planner_step(planner_slots, history.spec, attempt, raw, source=source,
                                  budget=budget, cancel=cancel, reading=reading.reading)


def _repeated(history: History, attempt: Attempt, raw: Any) -> Attempt | None:
    """The round stopped before the planner (``no_progress``) when its problem is one the
    planner already ran on for this job, else None. Checking and mapping cost milliseconds and
    give the same text each time; planning it again could cost the whole planner budget."""
    try:
        checked = check_extraction(history.spec.model, raw)
    except PlanningError:
        return None
    if not checked.ok:
        return None  # it fails at Level 1 in the planner step, which never plans it
    problem = to_problem_pddl(history.spec.model, checked.extraction)
    if repo.pddl_sha256(problem) not in history.planned:
        return None
    message = ("the repair produced a problem identical to an earlier revision, already "
               "planned; not planned again")
    return replace(
        attempt, raw_extraction=raw, extraction=checked.extraction, problem_pddl=problem,
        diagnostics=(*attempt.diagnostics, *checked.diagnostics,
                     Diagnostic(2, "repeated_revision", message)),
        failure_reason=FailureReason.NO_PROGRESS, failure_message=message,
    )
