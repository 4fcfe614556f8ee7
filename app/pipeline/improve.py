"""Background plan improvement: a succeeded job keeps searching for a cheaper plan (issue 29).

After a job's first plan (fast path or slow system), unless its ``quality`` is ``first``, the
process that finished it searches on for the job's improvement budget (request, else domain
``planner:``, else settings): the anytime steps of ``app.planning.improve`` bounded by the best
cost so far, then A* with LM-cut with the time left (``optimal`` gives it most of the budget),
which may prove the best plan optimal or leave a lower bound.

First plans come first. Each step is one planner run under a planner slot, taken only after no
first plan took one for a quarter of a second, while no one waits and another slot stays free,
and given back at once when someone starts to wait (the run is killed and redone later); its
processes run at a lower CPU priority than first plans'; at most ``improvement_concurrency``
improvements search at once per process.

Every step that ran is an attempt of kind ``plan_improvement`` with its config, cost and times.
A valid, strictly cheaper plan replaces the job's plan (its ``plan_revision`` grows, webhook
``job.plan_improved``), unless a backend has reported progress on the plan: then it is offered
as ``proposed_plan`` (webhook ``job.plan_proposed``), which ``POST /v1/jobs/{id}/proposal``
accepts. The improvement's state lists the plans the job held (``plans``: the first, then each
put in place, with its cost and since when), written with each. Cancelling the job (``DELETE``)
stops the search and keeps the plan; so does a plan put in place by an execution replan
(another problem). The searching process holds a lease on the job (its lease columns), renewed
while it searches: when that process dies or stops, another takes the search over with the
budget left (``app.pipeline.improve_recovery``).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, replace
from datetime import datetime, timedelta
from enum import StrEnum
from typing import Any, Literal

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.db.enums import JobStatus
from app.db.models import Job
from app.db.repo import ImprovementStart
from app.db.types import utcnow
from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.pipeline.domains import resolve_job_domain
from app.pipeline.records import Attempt, now
from app.pipeline.slots import PlannerSlots
from app.pipeline.store import store_attempt
from app.planning import (
    Diagnostic,
    DomainLibrary,
    DomainSpec,
    Extraction,
    Severity,
    SolverLimits,
    say_plan,
)
from app.planning.downward.solve import Outcome
from app.planning.improve import (
    MIN_STEP_S,
    PlanQuality,
    Schedule,
    Step,
    StepKind,
    StepOutcome,
    advance,
    run_step,
    schedule,
)

log = logging.getLogger("duplex.improve")

QUIET_S = 0.25
"""How long no first plan must have taken a planner slot before an improvement takes one: under
steady load improvements wait, they never hold a slot a first plan is about to want."""
SLOT_POLL_S = 0.05
"""How often a waiting improvement looks for a free slot no first plan waits for."""
PREEMPT_POLL_S = 0.02
"""How often a running step looks for a first plan waiting: the most it can delay one."""
JOB_POLL_S = 0.5
"""How often a running step reads its job (cancelled, replanned)."""
BACKGROUND_NICENESS = 10
"""Added to a planner run's niceness (5): on cores first plans share, theirs come first."""
IMPROVED = "plan_improved"
PROPOSED = "plan_proposed"
PROVEN = "plan_proven_optimal"
"""Diagnostic codes of an improvement attempt: what it did to the job's plan."""


class ImprovementState(StrEnum):
    RUNNING = "running"
    FINISHED = "finished"
    """The budget is spent, or nothing is left to search."""
    OPTIMAL = "optimal"
    """The best plan found (the job's, or the one it proposes) is proven optimal."""
    CANCELLED = "cancelled"
    STOPPED = "stopped"
    """The job's plan was replaced by another problem's (an execution replan) or accepted."""
    INTERRUPTED = "interrupted"
    """The process searching stopped (shutdown)."""


class PrioritySlots(PlannerSlots):
    """The planner slots, remembering when a first plan (anything but an improvement: a
    request, a replan, a repair round) last took one."""

    def __init__(self, value: int) -> None:
        super().__init__(value)
        self.first_taken_at = -math.inf
        self._background = False

    async def acquire(self) -> Literal[True]:
        taken = await super().acquire()
        if not self._background:
            self.first_taken_at = time.monotonic()
        return taken

    def free_for_background(self) -> bool:
        """A slot is free, no one waits, another stays free for the next first plan (with more
        than one slot), and no first plan took one for ``QUIET_S``."""
        spare = 1 if self.size > 1 else 0
        return (not self.waiting and not self.locked() and self.size - self.busy > spare
                and time.monotonic() - self.first_taken_at >= QUIET_S)

    async def acquire_background(self) -> None:
        """Take a slot ``free_for_background`` said is free (taken without yielding)."""
        self._background = True
        try:
            await self.acquire()
        finally:
            self._background = False


@dataclass(frozen=True)
class ImproveContext:
    sessions: async_sessionmaker[AsyncSession]
    library: DomainLibrary
    planner_slots: PrioritySlots
    memory_limit_mb: int
    default_quality: PlanQuality
    default_budget_s: float
    max_budget_s: float
    owner: str = "improver"
    """The lease owner this process's searches hold their jobs as."""
    lease_s: float = 30.0
    """How long a search's lease lasts unrenewed (it is renewed every third of it): how soon
    another process takes over the search of one that died."""
    notify: Callable[[str, str], Awaitable[None]] | None = None
    """Called with the job id and the webhook event (``job.plan_improved``, ...)."""

    def lease(self, state: dict[str, Any]) -> ImprovementStart:
        """``state`` with this process's lease on it, from now."""
        return ImprovementStart(state, self.owner, self.lease_until())

    def lease_until(self) -> datetime:
        return utcnow() + timedelta(seconds=self.lease_s)


@dataclass(frozen=True)
class Target:
    """What an improvement searches: the job's problem, its plan's revision and the best cost."""

    job_id: str
    spec: DomainSpec
    revision: int
    problem: str
    problem_revision_id: str | None
    extraction: Extraction | None
    raw_extraction: Any
    plan_cost: int
    """The cost of the job's plan of ``revision``."""
    cost: int
    """The best cost known: the job's plan's, or its proposal's (searches look below it)."""
    lower_bound: int | None
    proposal: dict[str, Any] | None = None
    """The plan this improvement proposed last (its ``proposed_plan``)."""


def job_quality(options: dict[str, Any] | None, spec: DomainSpec | None,
                defaults: ImproveContext) -> tuple[PlanQuality, float]:
    """The job's quality and improvement budget: its request's, else its domain's, else the
    server's; a budget at most ``max_budget_s``."""
    options = options or {}
    asked, budget = options.get("quality"), options.get("quality_budget_s")
    quality = (PlanQuality(asked) if asked is not None
               else spec.quality if spec is not None and spec.quality is not None
               else defaults.default_quality)
    seconds = (float(budget) if budget is not None
               else spec.quality_budget_s if spec is not None and spec.quality_budget_s is not None
               else defaults.default_budget_s)
    return quality, min(seconds, defaults.max_budget_s)


class Improver:
    """The improvements this process runs, each an asyncio task, cancelled at ``close``."""

    def __init__(self, ctx: ImproveContext, concurrency: int) -> None:
        self.ctx = ctx
        self._share = asyncio.Semaphore(concurrency)
        self._tasks: dict[str, asyncio.Task[None]] = {}

    def initial_state(self, options: dict[str, Any] | None, spec: DomainSpec | None
                      ) -> ImprovementStart | None:
        """The ``improvement`` a job with these options starts in once it succeeded, leased to
        this process (stored with its success, so whoever reads it sees it improving); None
        for quality first."""
        quality, budget = job_quality(options, spec, self.ctx)
        if quality is PlanQuality.FIRST:
            return None
        return self.ctx.lease({
            "state": str(ImprovementState.RUNNING), "quality": str(quality), "budget_s": budget,
            "started_at": utcnow().isoformat(), "finished_at": None, "reason": None,
            "steps": 0})

    def begin(self, job_id: str, state: dict[str, Any]) -> None:
        """Search for the job stored improving with ``state`` (``initial_state``), here."""
        if job_id in self._tasks:
            return
        task = asyncio.create_task(self._run(job_id, state), name=f"improve-{job_id}")
        self._tasks[job_id] = task
        task.add_done_callback(lambda _: self._tasks.pop(job_id, None))

    async def claim(self, job_id: str, options: dict[str, Any] | None,
                    spec: DomainSpec | None) -> bool:
        """Mark the succeeded job improving (one UPDATE) and start its search here, if its
        quality asks for one; False when it does not, or the job was claimed before."""
        start = self.initial_state(options, spec)
        if start is None:
            return False
        try:
            async with self.ctx.sessions() as session:
                claimed = await repo.start_improvement(session, job_id=job_id, start=start)
                await session.commit()
        except Exception:  # the first plan stands and is answered; only its improvement is lost
            log.exception("could not start a plan improvement", extra={"job_id": job_id})
            return False
        if claimed:
            self.begin(job_id, start.state)
        return claimed

    async def start(self, job_id: str) -> None:
        """``claim`` for a job the slow system finished (its options and domain read here);
        never raises: the job is final already, and its worker goes on."""
        try:
            async with self.ctx.sessions() as session:
                job = await repo.load_job(session, job_id=job_id)
                if job is None or job.improvement is not None:
                    return
                spec = await resolve_job_domain(session, self.ctx.library, job)
        except Exception:
            log.exception("could not start a plan improvement", extra={"job_id": job_id})
            return
        await self.claim(job_id, job.options, spec)

    async def _run(self, job_id: str, state: dict[str, Any]) -> None:
        search = asyncio.ensure_future(improve_job(self.ctx, job_id, state, self._share))
        renewal = asyncio.ensure_future(_renew(self.ctx, job_id))
        try:
            await asyncio.wait((search, renewal), return_when=asyncio.FIRST_COMPLETED)
            if not search.done():  # the lease is another process's now: it searches
                log.warning("plan improvement taken over", extra={"job_id": job_id})
                search.cancel()
            await search
        except asyncio.CancelledError:
            search.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await search
            raise
        except Exception:  # the job keeps its plan; the next improvement may do better
            log.exception("plan improvement crashed", extra={"job_id": job_id})
            with contextlib.suppress(Exception):
                await _end(self.ctx, job_id, ImprovementState.STOPPED,
                           "the improvement crashed; the service log has the details", state)
        finally:
            renewal.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await renewal

    async def close(self) -> None:
        tasks = list(self._tasks.values())
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)


async def load_target(ctx: ImproveContext, job: Job) -> tuple[Target, DomainSpec] | None:
    """What an improvement of the job would search, or None when it has nothing to improve
    (not succeeded, no plan or no problem kept, proven optimal, cancelled, domain gone)."""
    if (JobStatus(job.status) is not JobStatus.SUCCEEDED or job.plan is None
            or job.plan_cost is None or job.plan_optimal or job.cancel_requested):
        return None
    async with ctx.sessions() as session:
        # The job's own version: a newer one never reaches a plan made with an older one.
        spec = await resolve_job_domain(session, ctx.library, job)
        attempts = await repo.list_plan_attempts(session, job_id=job.id, plan=job.plan,
                                                 with_revisions=True)
    found = next((a for a in attempts if a.revision is not None), None)
    if spec is None or found is None or found.revision is None:
        return None
    extraction = (None if found.checked_extraction is None
                  else Extraction.from_json(found.checked_extraction))
    bound = None if job.plan_lower_bound is None else round(job.plan_lower_bound)
    cost = round(job.plan_cost)
    return Target(job.id, spec, job.plan_revision, found.revision.pddl, found.revision.id,
                  extraction, found.extraction, cost, cost, bound), spec


async def improve_job(ctx: ImproveContext, job_id: str, state: dict[str, Any],
                      share: asyncio.Semaphore) -> None:
    """Search for cheaper plans of the claimed job within ``state``'s budget (the module)."""
    try:
        # Its turn first: a job waiting behind other improvements reads nothing and loses no
        # budget (it counts from here).
        async with share:
            ended, reason = await _improve(ctx, job_id, state)
    except asyncio.CancelledError:
        await asyncio.shield(_end(ctx, job_id, ImprovementState.INTERRUPTED,
                                  "the process searching stopped", state))
        raise
    await _end(ctx, job_id, ended, reason, state)


async def _improve(ctx: ImproveContext, job_id: str, state: dict[str, Any]
                   ) -> tuple[ImprovementState, str]:
    async with ctx.sessions() as session:
        job = await repo.load_job(session, job_id=job_id)
    found = None if job is None else await load_target(ctx, job)
    if job is None or found is None:
        return ImprovementState.FINISHED, "nothing to improve"
    target, _ = found
    if not state.get("plans"):  # a search taken over has them from its first process
        # The plans the job held start with the one searched from, held since it succeeded.
        state["plans"] = [_held(target.revision, target.plan_cost, job.planner_config,
                                job.finished_at or utcnow())]
        async with ctx.sessions() as session:
            await repo.update_improvement(session, job_id=job_id, owner=ctx.owner,
                                          state=state)
            await session.commit()
    if target.cost == 0:  # the goal held already: no plan costs less than the empty one
        async with ctx.sessions() as session:
            await repo.record_bound(session, job_id=job_id, revision=target.revision,
                                    lower_bound=0.0, optimal=True)
            await session.commit()
        return ImprovementState.OPTIMAL, "the empty plan costs nothing"
    quality = PlanQuality(state["quality"])
    # A search taken over goes on with what the earlier processes left (improve_recovery).
    budget = float(state["budget_s"]) - float(state.get("searched_s", 0.0))
    return await _search(ctx, target, quality, budget, state)


def _held(revision: int, cost: float, config: str | None, at: datetime) -> dict[str, Any]:
    """One entry of the improvement's ``plans``: a plan the job held from ``at``."""
    return {"revision": revision, "cost": float(cost), "config": config, "at": at.isoformat()}


async def _end(ctx: ImproveContext, job_id: str, ended: ImprovementState, reason: str,
               state: dict[str, Any]) -> None:
    """Record how the search ended. Interrupted, the lease stays, run out at once, so that
    another process (or this one's next start) takes the search over."""
    ended_state = {**state, "state": str(ended), "reason": reason,
                   "finished_at": utcnow().isoformat()}
    async with ctx.sessions() as session:
        if ended is ImprovementState.INTERRUPTED:
            await repo.interrupt_improvement(session, job_id=job_id, owner=ctx.owner,
                                             state=ended_state)
        else:
            await repo.end_improvement(session, job_id=job_id, owner=ctx.owner,
                                       state=ended_state)
        await session.commit()


async def _renew(ctx: ImproveContext, job_id: str) -> None:
    """Renew the search's lease every third of it; return once the lease is no longer ours. A
    renewal that fails (the database away a moment) is tried again at the next."""
    while True:
        await asyncio.sleep(ctx.lease_s / 3)
        try:
            async with ctx.sessions() as session:
                held = await repo.renew_improvement(session, job_id=job_id, owner=ctx.owner,
                                                    expires_at=ctx.lease_until())
                await session.commit()
        except Exception:
            log.warning("could not renew an improvement's lease", extra={"job_id": job_id},
                        exc_info=True)
            continue
        if not held:
            return


async def _search(ctx: ImproveContext, target: Target, quality: PlanQuality, budget: float,
                  state: dict[str, Any]) -> tuple[ImprovementState, str]:
    steps = schedule(Schedule.of(quality, budget, now=time.monotonic()))
    ran: StepOutcome | None = None
    scheduled = advance(steps, None)
    while scheduled is not None:
        step, until = scheduled
        found = await _run(ctx, target, step, until=until)
        if isinstance(found, tuple):
            return found
        ran = found
        if ran is not None:
            # Every plan put in place joins plans, the optimal search's too (the chart's points).
            target, applied = await apply_step(ctx, target, ran, state)
            state["steps"] += 1
            if applied is not None:
                return applied
        scheduled = advance(steps, ran)
    if ran is not None and ran.step.kind is StepKind.OPTIMAL and ran.proven:
        whose = "the job's plan" if target.cost == target.plan_cost else "the proposed plan"
        return ImprovementState.OPTIMAL, f"{ran.step.name} proved {whose} optimal"
    return ImprovementState.FINISHED, "the improvement budget is spent"


async def _background_slot(ctx: ImproveContext, target: Target, until: float
                           ) -> bool | tuple[ImprovementState, str]:
    """Take a planner slot once ``free_for_background``: True when taken, False when
    ``until`` came too near first, or why the improvement stops (read from the job)."""
    slots = ctx.planner_slots
    read_at = time.monotonic() + JOB_POLL_S
    while not slots.free_for_background():
        if until - time.monotonic() < MIN_STEP_S:
            return False
        if time.monotonic() >= read_at:
            read_at = time.monotonic() + JOB_POLL_S
            stop = await _job_stop(ctx, target)
            if stop is not None:
                return stop
        await asyncio.sleep(SLOT_POLL_S)
    await slots.acquire_background()
    return True


async def _job_stop(ctx: ImproveContext, target: Target) -> tuple[ImprovementState, str] | None:
    """Why the improvement must stop now, read from the job, or None."""
    async with ctx.sessions() as session:
        job = await repo.load_job(session, job_id=target.job_id)
    if job is None:
        return ImprovementState.STOPPED, "the job is gone"
    if job.cancel_requested:
        return ImprovementState.CANCELLED, "cancelled by the client"
    if job.plan_revision != target.revision or JobStatus(job.status) is not JobStatus.SUCCEEDED:
        return ImprovementState.STOPPED, "another plan replaced the one being improved"
    return None


async def _run(ctx: ImproveContext, target: Target, step: Step, *, until: float
               ) -> StepOutcome | tuple[ImprovementState, str] | None:
    """Run ``step`` under a background slot until ``until``; a run a first plan preempted is
    run again. Returns its outcome, why the improvement stops, or None once ``until`` is too
    near for a run."""
    while True:
        stop = await _job_stop(ctx, target)
        if stop is not None:
            return stop
        taken = await _background_slot(ctx, target, until)
        if taken is not True:
            return None if taken is False else taken
        cancel = threading.Event()
        try:
            left = until - time.monotonic()
            if left < MIN_STEP_S:
                return None
            limits = SolverLimits(time_limit_s=left, memory_limit_mb=ctx.memory_limit_mb,
                                  extra_niceness=BACKGROUND_NICENESS)
            work = asyncio.ensure_future(asyncio.to_thread(
                run_step, target.spec.pddl_text, target.problem, step, bound=target.cost,
                limits=limits, cancel=cancel))
            why = await _watch(ctx, target, work, cancel)
            outcome = await work
        finally:
            cancel.set()
            ctx.planner_slots.release()
        if why is not None:
            return why
        if outcome.result.outcome is not Outcome.CANCELLED:
            return outcome
        # Preempted by a first plan: the slot went to it; this step runs again after.


async def _watch(ctx: ImproveContext, target: Target, work: asyncio.Future[StepOutcome],
                 cancel: threading.Event) -> tuple[ImprovementState, str] | None:
    """While ``work`` runs: stop it when a first plan waits for a slot (None: run it again)
    or the job says stop (returned)."""
    read_at = time.monotonic() + JOB_POLL_S
    while not work.done():
        await asyncio.wait((work,), timeout=PREEMPT_POLL_S)
        if work.done():
            break
        if ctx.planner_slots.waiting:
            cancel.set()
            return None
        if time.monotonic() >= read_at:
            read_at = time.monotonic() + JOB_POLL_S
            stop = await _job_stop(ctx, target)
            if stop is not None:
                cancel.set()
                return stop
    return None


async def apply_step(ctx: ImproveContext, target: Target, ran: StepOutcome,
                     state: dict[str, Any] | None = None
                     ) -> tuple[Target, tuple[ImprovementState, str] | None]:
    """Store the step as an attempt and do what it found to the job: replace its plan, propose
    one, record a bound. A plan put in place joins ``state``'s ``plans`` (the improvement's
    state, written with it). Returns the target to search on, and why to stop (None: go on)."""
    changed: tuple[Target, tuple[ImprovementState, str] | None] = (target, None)
    event: str | None = None
    note: Diagnostic | None = None
    async with ctx.sessions() as session:
        if ran.improved and ran.cost is not None:
            cost = ran.cost
            words = list(say_plan(target.spec.glossary, ran.result.plan))
            lower = cost if ran.proven else target.lower_bound
            optimal = lower is not None and lower >= cost
            proposal = {"plan": list(ran.result.plan), "plan_words": words, "cost": cost,
                        "config": ran.step.name, "lower_bound": lower, "optimal": optimal,
                        "revision": target.revision}
            at = utcnow()
            grown = None if state is None else {**state, "plans": [
                *state.get("plans", []), _held(target.revision + 1, cost, ran.step.name, at)]}
            if await repo.replace_plan(
                    session, job_id=target.job_id, revision=target.revision,
                    plan=list(ran.result.plan), words=words, cost=float(cost),
                    config=ran.step.name, lower_bound=None if lower is None else float(lower),
                    optimal=optimal, improvement=grown, now=at):
                if state is not None and grown is not None:
                    state["plans"] = grown["plans"]
                event, note = "job.plan_improved", Diagnostic(
                    3, IMPROVED, f"{ran.step.name} found a plan of cost {cost} (was "
                    f"{target.cost}); it replaced the job's plan as revision "
                    f"{target.revision + 1}", Severity.INFO)
                changed = (replace(target, revision=target.revision + 1, plan_cost=cost,
                                   cost=cost, lower_bound=lower), None)
            elif await repo.propose_plan(session, job_id=target.job_id,
                                         revision=target.revision, proposal=proposal):
                event, note = "job.plan_proposed", Diagnostic(
                    3, PROPOSED, f"{ran.step.name} found a plan of cost {cost} (the job's costs "
                    f"{target.plan_cost}); progress was reported on the job's plan, so it is "
                    "offered as proposed_plan", Severity.INFO)
                changed = (replace(target, cost=cost, lower_bound=lower, proposal=proposal),
                           None)
            else:
                stop = await _job_stop(ctx, target)
                changed = (target, stop or (ImprovementState.STOPPED, "the job changed"))
        elif ran.lower_bound is not None and (ran.proven or target.lower_bound is None
                                             or ran.lower_bound > target.lower_bound):
            # A proof is of the best plan known: the job's own, or the proposal.
            optimal = ran.proven and target.cost == target.plan_cost
            if await repo.record_bound(session, job_id=target.job_id, revision=target.revision,
                                       lower_bound=float(ran.lower_bound), optimal=optimal):
                changed = (replace(target, lower_bound=ran.lower_bound), None)
            if ran.proven and target.proposal is not None and not optimal:
                proven = {**target.proposal, "lower_bound": ran.lower_bound, "optimal": True}
                if await repo.propose_plan(session, job_id=target.job_id,
                                           revision=target.revision, proposal=proven):
                    changed = (replace(changed[0], proposal=proven), None)
            if ran.proven:
                whose = "the job's plan" if optimal else "the proposed plan"
                note = Diagnostic(3, PROVEN, f"{ran.step.name} proved that no plan costs less "
                                  f"than {ran.lower_bound}: {whose} is optimal", Severity.INFO)
        await store_attempt(session, job_id=target.job_id, attempt=_attempt(target, ran, note),
                            parent_revision_id=target.problem_revision_id)
        await session.commit()
    if event is not None and ctx.notify is not None:
        await ctx.notify(target.job_id, event)
    return changed


def _attempt(target: Target, ran: StepOutcome, note: Diagnostic | None) -> Attempt:
    result, validation = ran.result, ran.validation
    reason: FailureReason | None = None
    message = ""
    if validation is not None and not validation.valid:
        reason, message = FailureReason.INVALID_PLAN, (
            f"{ran.step.name}'s plan failed validation: {validation.reason}")
    elif not ran.improved:
        reason = (FailureReason.PLANNER_TIMEOUT if result.outcome is Outcome.TIMEOUT
                  else FailureReason.NO_PROGRESS)
        message = (f"{ran.step.name} found no plan cheaper than {ran.bound}: {result.message}"
                   if ran.cost is None else
                   f"{ran.step.name}'s plan costs {ran.cost}, not less than {ran.bound}")
    finished = now()
    return Attempt(
        system=System.SLOW, round=0, kind=RoundKind.PLAN_IMPROVEMENT, extractor=Extractor.STORED,
        raw_extraction=target.raw_extraction, extraction=target.extraction,
        problem_pddl=target.problem, solve=result, validation=validation,
        diagnostics=() if note is None else (note,), failure_reason=reason,
        failure_message=message, plan=result.plan if ran.improved else (),
        plan_words=tuple(say_plan(target.spec.glossary, result.plan)) if ran.improved else (),
        timings={"plan_s": result.planner_time_s}, finished_at=finished,
        started_at=finished - timedelta(seconds=max(result.planner_time_s, 0.0)),
    )
