"""The one shared resources object of a process: engine, sessions, HTTP client, queue, LLMs.

Built in the FastAPI lifespan and in the worker's startup; nothing of this lives in module
globals.
"""

from __future__ import annotations

import asyncio
import logging
import os
import socket
import uuid
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass

import httpx
from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from app.api.auth import KeyCache, RateLimiter
from app.api.event_streams import EventHub, StreamLimits
from app.config import Settings
from app.db.session import (
    make_engine,
    make_sessionmaker,
    make_sync_engine,
    make_sync_sessionmaker,
)
from app.db.transactions import Transactions
from app.llm.client import LLMClient
from app.metrics import Metrics
from app.pipeline.fast import FastContext, PlannerSlots
from app.pipeline.jobs import handle_slow_job
from app.pipeline.slow import SlowContext
from app.pipeline.webhooks import WebhookSender, deliver
from app.planning.domains.library import DomainLibrary, load_library
from app.planning.downward.process_guard import sweep_stale_work_dirs
from app.planning.downward.solve import SolverLimits
from app.queue import JobQueue

log = logging.getLogger("duplex.resources")


@dataclass(frozen=True)
class Resources:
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
    limiter: RateLimiter
    keys: KeyCache
    streams: EventHub
    """Open job event streams: their caps and one shared poll per watched job."""
    instance_id: str
    queue_box: list[JobQueue]
    """Set once at start-up (the in-process queue needs the resources to exist first)."""

    background: set[asyncio.Future[None]]
    """Fire-and-forget work (webhook deliveries) kept referenced until it ends."""

    @property
    def fast_owner(self) -> str:
        """The lease owner the fast path holds its jobs under. Not ``instance_id``, which this
        process's in-process worker claims jobs with: a fast request that outlived its lease
        must not finish a job that the worker has taken over meanwhile."""
        return f"{self.instance_id}:fast"

    @property
    def queue(self) -> JobQueue:
        return self.queue_box[0]

    def spawn(self, work: Awaitable[None] | None) -> None:
        """Run ``work`` in the background; it is awaited (not lost) at shutdown."""
        if work is None:
            return
        task = asyncio.ensure_future(work)
        self.background.add(task)
        task.add_done_callback(self.background.discard)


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
        return super().render(own | (gauges or {}))


def instance_name(role: str) -> str:
    return f"{role}-{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:6]}"


@asynccontextmanager
async def open_resources(settings: Settings, *, role: str,
                         library: DomainLibrary | None = None) -> AsyncIterator[Resources]:
    """Open everything a process needs and close it again, in reverse order."""
    # A live solve holds its work dir's lock: an unheld one was left by a process that died.
    swept = await asyncio.to_thread(sweep_stale_work_dirs)
    if swept:
        log.info("removed planner work dirs of dead processes", extra={"count": len(swept)})
    if library is None:
        library = await asyncio.to_thread(load_library, settings.domains_dir,
                                          cache_dir=settings.cache_dir)
    engine = make_engine(settings.database_url)
    sessions = make_sessionmaker(engine)
    sync_engine = make_sync_engine(settings.database_url)
    transactions = Transactions(
        sessions, make_sync_sessionmaker(sync_engine) if sync_engine is not None else None)
    http = httpx.AsyncClient()
    # Not ``http``: LLM servers are often on loopback, a webhook URL is the client's to choose.
    webhooks = WebhookSender.open(settings.webhook_policy(), deadline_s=settings.webhook_timeout_s,
                                  default_secret=settings.webhook_secret)
    slots = PlannerSlots(settings.planner_concurrency)
    fast_cfg, slow_cfg = settings.fast_llm(), settings.slow_llm()
    metrics = SlotMetrics(slots)

    async def notify(job_id: str) -> None:
        await deliver(sessions, webhooks, job_id)

    slow = SlowContext(
        sessions=sessions, library=library,
        slow_llm=LLMClient(slow_cfg, http) if slow_cfg else None,
        planner_slots=slots, max_rounds=settings.max_repair_rounds,
        planner_limits=SolverLimits(time_limit_s=settings.slow_planner_time_limit_s,
                                    memory_limit_mb=settings.planner_memory_limit_mb),
        lease_s=settings.job_lease_s, notify=notify,
    )
    resources = Resources(
        settings=settings, library=library, engine=engine, sessions=sessions,
        transactions=transactions, http=http,
        fast=FastContext(llm=LLMClient(fast_cfg, http) if fast_cfg else None,
                         planner_slots=slots),
        slow=slow, metrics=metrics,
        limiter=RateLimiter(settings.rate_limit_per_minute), keys=KeyCache(),
        streams=EventHub(sessions, metrics, StreamLimits(
            per_key=settings.sse_max_streams_per_key, overall=settings.sse_max_streams,
            lifetime_s=settings.sse_max_stream_s)),
        instance_id=instance_name(role), queue_box=[], background=set(),
    )
    try:
        yield resources
    finally:
        if resources.background:
            await asyncio.wait(resources.background, timeout=30)
        for queue in resources.queue_box:
            await queue.close()
        await http.aclose()
        await webhooks.aclose()
        await engine.dispose()
        if sync_engine is not None:
            sync_engine.dispose()


def slow_handler(resources: Resources) -> Callable[[str], Awaitable[object]]:
    """The in-process queue's handler: the same job function the arq worker runs."""

    async def run(job_id: str) -> object:
        for try_no in range(1, 100):
            retry = await handle_slow_job(resources.slow, job_id, owner=resources.instance_id,
                                          try_no=try_no,
                                          max_crashes=resources.settings.max_job_crashes)
            if not retry:
                return None
            await asyncio.sleep(min(2.0 ** try_no, 30.0))
        return None

    return run
