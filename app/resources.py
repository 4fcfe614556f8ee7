"""The one shared resources object of a process, and the one wiring that builds it
(``open_resources``) for the API, the arq worker, the CLI and the benchmark: engine, sessions,
HTTP client, LLMs, planner slots, the queue, and the sweeper where this process runs slow jobs.

Built in the FastAPI lifespan, the worker's startup and the commands; nothing of this lives in
module globals. What only the API serves with (key cache, rate limiter, event streams) is the
API's own (``app.api.state``).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import socket
import uuid
from collections.abc import AsyncIterator, Awaitable
from contextlib import asynccontextmanager
from dataclasses import dataclass
from enum import StrEnum
from functools import partial

import httpx
from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from app.config import Settings
from app.db.session import (
    make_engine,
    make_sessionmaker,
    make_sync_engine,
    make_sync_sessionmaker,
)
from app.db.unit_of_work import Transactions
from app.llm.client import LLMClient
from app.llm.transport import open_llm_http
from app.metrics import Metrics
from app.pipeline.context import UseCaseContext
from app.pipeline.fast import FastContext
from app.pipeline.improve import ImproveContext, Improver, PrioritySlots
from app.pipeline.improve_recovery import recover_forever, recover_improvements
from app.pipeline.jobs import release_orphans, run_with_retries, sweep, sweep_forever
from app.pipeline.slots import PlannerSlots
from app.pipeline.slow import SlowContext
from app.planning import DomainLibrary, load_library
from app.planning.downward import planner_paths, warm
from app.planning.downward.process_guard import sweep_stale_work_dirs
from app.planning.model.errors import PlannerUnavailableError
from app.queue import ArqQueue, InProcessQueue, JobQueue
from app.webhooks.deliver import WebhookSender, deliver

log = logging.getLogger("duplex.resources")


class Role(StrEnum):
    """What a process is: it names the process's lease owner and decides what it runs."""

    API = "api"
    WORKER = "worker"
    CLI = "cli"
    BENCH = "bench"


@dataclass(frozen=True)
class Resources:
    """Everything a process shares between its requests or jobs, opened and closed together by
    ``open_resources``; the use cases see only their part of it (``use_cases``)."""

    settings: Settings
    library: DomainLibrary
    engine: AsyncEngine
    sessions: async_sessionmaker[AsyncSession]
    transactions: Transactions
    """Whole transactions of synchronous work (the fast path's writes): see its module."""
    http: httpx.AsyncClient
    fast: FastContext
    slow: SlowContext
    metrics: Metrics
    instance_id: str
    queue: JobQueue
    background: set[asyncio.Future[None]]
    """Fire-and-forget work (webhook deliveries) kept referenced until it ends."""
    use_cases: UseCaseContext
    """The part of these the request use cases work with (``submit_plan``, ``report_progress``)."""
    improver: Improver | None = None
    """Succeeded jobs' background plan improvement (API and worker processes only)."""

    def spawn(self, work: Awaitable[None] | None) -> None:
        """Run ``work`` in the background; it is awaited (not lost) at shutdown."""
        _spawn(self.background, work)


def _spawn(background: set[asyncio.Future[None]], work: Awaitable[None] | None) -> None:
    if work is None:
        return
    task = asyncio.ensure_future(work)
    background.add(task)
    task.add_done_callback(background.discard)


class SlotMetrics(Metrics):
    """The process's metrics, with the planner slots' state as gauges on every scrape."""

    def __init__(self, slots: PlannerSlots) -> None:
        super().__init__()
        self._slots = slots

    def render(self, gauges: dict[str, tuple[str, float]] | None = None) -> str:
        own = {
            "duplex_planner_queue_length": ("Planner runs waiting for a planner slot",
                                            float(self._slots.waiting)),
            "duplex_planner_slots_busy": ("Planner slots in use", float(self._slots.busy)),
            "duplex_planner_slots": ("Planner slots (DUPLEX_PLANNER_CONCURRENCY)",
                                     float(self._slots.size)),
        }
        translator = warm.stats()
        own |= {
            "duplex_warm_translator_up": ("1 while the warm translator's helper is ready",
                                          float(translator.running)),
            "duplex_warm_translator_starts": ("Warm translator helpers started (restarts included)",
                                              float(translator.starts)),
            "duplex_warm_translator_fallbacks": ("Planner components run cold while the warm "
                                                 "path was enabled", float(translator.fallbacks)),
        }
        return super().render(own | (gauges or {}))


def _start_warm_translator() -> None:
    """Start the planner's warm translator in the background so the first solve is warm too;
    solves run cold until it is ready (app/planning/downward/warm.py)."""
    with contextlib.suppress(PlannerUnavailableError):  # the first solve reports it
        warm.start(planner_paths(), wait_s=0)


def instance_name(role: str) -> str:
    return f"{role}-{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:6]}"


@asynccontextmanager
async def open_resources(settings: Settings, role: Role, queue: JobQueue | None = None, *,
                         llm: bool = True, library: DomainLibrary | None = None
                         ) -> AsyncIterator[Resources]:
    """Open everything a process of ``role`` needs and close it again, in reverse order.

    ``queue``: the caller's (the arq worker's own pool), left open at the end; None: built here
    and closed here: for the API arq on ``REDIS_URL`` when set, otherwise (and for the CLI and
    the benchmark, which never enqueue) the in-process queue, which runs the slow system's job
    function in this process. The worker, and an API with the in-process queue, also run the
    sweeper. ``llm``: False leaves both models out (rules extractor, no slow model)."""
    # A live solve holds its work dir's lock: an unheld one was left by a process that died.
    swept = await asyncio.to_thread(sweep_stale_work_dirs)
    if swept:
        log.info("removed planner work dirs of dead processes", extra={"count": len(swept)})
    if library is None:
        library = await asyncio.to_thread(load_library, settings.domains_dir,
                                          cache_dir=settings.cache_dir)
    async with contextlib.AsyncExitStack() as stack:
        engine = make_engine(settings.database_url)
        stack.push_async_callback(engine.dispose)
        sessions = make_sessionmaker(engine)
        sync_engine = make_sync_engine(settings.database_url)
        if sync_engine is not None:
            stack.callback(sync_engine.dispose)
        transactions = Transactions(
            sessions, make_sync_sessionmaker(sync_engine) if sync_engine is not None else None)
        # Not ``http``: LLM servers are often on loopback, a webhook URL is the client's.
        webhooks = WebhookSender.open(settings.webhook_policy(),
                                      deadline_s=settings.webhook_timeout_s,
                                      default_secret=settings.webhook_secret)
        stack.push_async_callback(webhooks.aclose)
        http = await stack.enter_async_context(open_llm_http())
        slots = PrioritySlots(settings.planner_concurrency)
        warm.use(settings.warm_translator)
        if role in (Role.API, Role.WORKER):
            _start_warm_translator()
        fast_cfg = settings.fast_llm() if llm else None
        slow_cfg = settings.slow_llm() if llm else None

        async def notify(job_id: str) -> None:
            await deliver(sessions, webhooks, job_id)

        async def notify_event(job_id: str, event: str) -> None:
            await deliver(sessions, webhooks, job_id, event=event)

        instance_id = instance_name(role)
        improver: Improver | None = None
        if role in (Role.API, Role.WORKER):
            improver = Improver(ImproveContext(
                sessions=sessions, library=library, planner_slots=slots,
                memory_limit_mb=settings.planner_memory_limit_mb,
                default_quality=settings.plan_quality, default_budget_s=settings.quality_budget_s,
                max_budget_s=settings.max_quality_budget_s,
                owner=f"{instance_id}:improve", lease_s=settings.improvement_lease_s,
                notify=notify_event),
                settings.improvement_concurrency)
            # Before the engine closes (the stack unwinds in reverse): a search records its end.
            stack.push_async_callback(improver.close)
        slow = SlowContext(
            sessions=sessions, library=library,
            slow_llm=LLMClient(slow_cfg, http) if slow_cfg else None,
            planner_slots=slots, max_rounds=settings.max_repair_rounds,
            planner_limits=settings.slow_limits(),
            lease_s=settings.job_lease_s, notify=notify,
            succeeded=None if improver is None else improver.start,
        )
        if queue is None:
            queue = await _open_queue(settings, role, slow, instance_id)
            stack.push_async_callback(queue.close)
        background: set[asyncio.Future[None]] = set()
        stack.push_async_callback(_wait_for, background)
        fast = FastContext(llm=LLMClient(fast_cfg, http) if fast_cfg else None,
                           planner_slots=slots)
        metrics = SlotMetrics(slots)
        use_cases = UseCaseContext(
            settings=settings, library=library, sessions=sessions, transactions=transactions,
            metrics=metrics, queue=queue, fast=fast, slow=slow,
            spawn=partial(_spawn, background), fast_owner=f"{instance_id}:fast",
            improver=improver)
        resources = Resources(
            settings=settings, library=library, engine=engine, sessions=sessions,
            transactions=transactions, http=http, fast=fast, slow=slow, metrics=metrics,
            instance_id=instance_id, queue=queue, background=background, use_cases=use_cases,
            improver=improver,
        )
        if role is Role.WORKER or (role is Role.API and isinstance(queue, InProcessQueue)):
            await _start_sweeper(stack, resources, embedded=role is Role.API)
        yield resources


async def _open_queue(settings: Settings, role: Role, slow: SlowContext,
                      instance_id: str) -> JobQueue:
    if role is Role.API and settings.redis_url:
        try:
            return await ArqQueue.connect(settings.redis_url)
        except Exception as exc:
            raise RuntimeError(f"cannot reach Redis at {settings.redis_url}: {exc}") from exc

    async def run(job_id: str) -> None:
        await run_with_retries(slow, job_id, owner=instance_id,
                               max_crashes=settings.max_job_crashes)

    return InProcessQueue(run, settings.worker_concurrency)


async def _start_sweeper(stack: contextlib.AsyncExitStack, resources: Resources, *,
                         embedded: bool) -> None:
    """Run the sweeper until the resources close. ``embedded``: this process is the only
    worker, so its start first hands back every job a previous run of it held and queues every
    queued job at once."""
    if embedded:
        await release_orphans(resources.sessions)
        await sweep(resources.sessions, resources.queue, queued_grace_s=0)
    sweepers = [asyncio.create_task(
        sweep_forever(resources.sessions, resources.queue,
                      interval_s=resources.settings.sweep_interval_s, sweep_first=not embedded),
        name="sweeper")]
    if resources.improver is not None:
        # Searches whose process died: the only worker's start takes over every one at once.
        await recover_improvements(resources.improver, every_lease=embedded)
        sweepers.append(asyncio.create_task(
            recover_forever(resources.improver, interval_s=resources.settings.sweep_interval_s),
            name="improvement-sweeper"))

    async def stop() -> None:
        for task in sweepers:
            task.cancel()
        for task in sweepers:
            with contextlib.suppress(asyncio.CancelledError):
                await task

    stack.push_async_callback(stop)


async def _wait_for(background: set[asyncio.Future[None]]) -> None:
    if background:
        await asyncio.wait(background, timeout=30)
