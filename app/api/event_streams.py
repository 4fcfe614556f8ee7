"""Job event streams (``GET /v1/jobs/{id}/events``), bounded: caps on open streams per key and
per process, one shared database poll per watched job, and a lifetime per stream.

The database is the source of truth and workers may run elsewhere, so a watched job is polled.
The first stream of a job starts its *feed* (one poll task); later streams of that job read the
feed's snapshots; the last to leave stops it. N streams on a job cost one query per poll, and
each change is rendered once, not once per stream.
"""

from __future__ import annotations

import asyncio
import json
import logging
from collections.abc import AsyncGenerator, AsyncIterator, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from starlette.responses import StreamingResponse
from starlette.types import Receive, Scope, Send

from app.api.views import attempt_out, job_out
from app.db import repo
from app.db.enums import JobStatus
from app.db.models import Attempt, Job
from app.metrics import Metrics

log = logging.getLogger("duplex.api")

POLL_S = 0.5
"""How often a watched job is read from the database."""
HEARTBEAT_S = 15.0
"""A comment line this often on an idle stream keeps proxies from closing it."""
RECONNECT_MS = 2000
"""The ``retry:`` hint: how long an EventSource waits before it reconnects."""
CAP_RETRY_AFTER_S = 10
"""Retry-After of a refused stream: slots free when clients leave, which no one can predict."""

FeedKey = tuple[str, str]
"""(tenant, job id): a feed reads the job as its tenant does."""


@dataclass(frozen=True)
class StreamLimits:
    per_key: int
    """Open streams one API key (or one address, without a key) may hold."""
    overall: int
    """Open streams this process holds."""
    lifetime_s: float
    """After this the server ends a stream with a ``retry:`` hint; the client reconnects."""


@dataclass(frozen=True)
class StreamRefusal:
    """Why a stream was not opened: the cap of ``scope`` ("key" or "server") is reached."""

    scope: str
    limit: int

    @property
    def detail(self) -> str:
        whose = "this caller (its API key or address)" if self.scope == "key" else "this server"
        return (f"{whose} already has {self.limit} open event streams, its limit: close one, or "
                "poll GET /v1/jobs/{id} with If-None-Match instead")


@dataclass(frozen=True)
class StreamLease:
    """One admitted stream's slot, given back exactly once by ``EventStreamResponse``."""

    hub: EventHub
    key: str

    def release(self) -> None:
        self.hub.release(self.key)


@dataclass(frozen=True)
class JobSnapshot:
    """What one poll read, rendered as SSE frames once for every stream of the job."""

    version: int
    attempts: tuple[str, ...]
    """One ``attempt`` frame per attempt, in order."""
    status: str
    """The ``status`` frame."""
    end: str | None
    """The ``end`` frame when the job is final, else None."""


def sse(event: str, data: BaseModel | dict[str, Any], event_id: str | None = None) -> str:
    head = f"id: {event_id}\n" if event_id else ""
    text = (data.model_dump_json() if isinstance(data, BaseModel)
            else json.dumps(data, separators=(",", ":")))
    return f"{head}event: {event}\ndata: {text}\n\n"


class _Feed:
    """One watched job: the latest snapshot, and an event set whenever it changes."""

    def __init__(self) -> None:
        self.latest: JobSnapshot | None = None
        self.failure: str | None = None
        """Why the feed stopped before the job was final (then its poll task has ended)."""
        self.streams = 0
        self.task: asyncio.Task[None] | None = None
        self.changed = asyncio.Event()

    def publish(self, snapshot: JobSnapshot | None = None, failure: str | None = None) -> None:
        if snapshot is not None:
            self.latest = snapshot
        self.failure = failure
        # A fresh event per change: every stream waiting on the old one wakes exactly once.
        changed, self.changed = self.changed, asyncio.Event()
        changed.set()

    @property
    def failed(self) -> bool:
        return self.failure is not None


class EventHub:
    """The process's event streams: admission against the caps, and one feed per watched job.
    Lives in the resources object; touched only from the event loop."""

    def __init__(self, sessions: async_sessionmaker[AsyncSession], metrics: Metrics,
                 limits: StreamLimits) -> None:
        self.limits = limits
        self._sessions = sessions
        self._metrics = metrics
        self._open: dict[str, int] = {}
        self._total = 0
        self._feeds: dict[FeedKey, _Feed] = {}

    def admit(self, key: str) -> StreamLease | StreamRefusal:
        """Take a slot for a stream of ``key``, or say which cap refuses it."""
        refusal = (StreamRefusal("server", self.limits.overall)
                   if self._total >= self.limits.overall
                   else StreamRefusal("key", self.limits.per_key)
                   if self._open.get(key, 0) >= self.limits.per_key else None)
        if refusal is not None:
            self._metrics.inc("duplex_sse_streams_refused_total",
                              "Event streams refused by a cap", scope=refusal.scope)
            return refusal
        self._open[key] = self._open.get(key, 0) + 1
        self._total += 1
        return StreamLease(self, key)

    def release(self, key: str) -> None:
        """Give back a slot ``admit`` took (through its lease)."""
        left = self._open.pop(key) - 1
        if left:
            self._open[key] = left
        self._total -= 1

    async def events(self, tenant: str, job_id: str) -> AsyncGenerator[str, None]:
        """The stream of one job: its history, then its changes, until it is final or the
        stream's lifetime is up (then a ``retry:`` hint)."""
        key = (tenant, job_id)
        feed = self._join(key)
        try:
            async for frame in self._follow(feed, job_id):
                yield frame
        finally:
            self._leave(key, feed)

    def _join(self, key: FeedKey) -> _Feed:
        feed = self._feeds.get(key)
        if feed is None or feed.failed:
            feed = self._feeds[key] = _Feed()
            feed.task = asyncio.create_task(self._poll(feed, *key), name=f"sse-feed-{key[1]}")
        feed.streams += 1
        return feed

    def _leave(self, key: FeedKey, feed: _Feed) -> None:
        feed.streams -= 1
        if feed.streams:
            return
        if feed.task is not None:
            feed.task.cancel()
        if self._feeds.get(key) is feed:
            del self._feeds[key]

    async def _follow(self, feed: _Feed, job_id: str) -> AsyncIterator[str]:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.limits.lifetime_s
        version, sent = -1, 0
        yield f"retry: {RECONNECT_MS}\n\n"
        while True:
            changed, snapshot = feed.changed, feed.latest
            if snapshot is not None and snapshot.version != version:
                for frame in snapshot.attempts[sent:]:
                    yield frame
                sent, version = len(snapshot.attempts), snapshot.version
                yield snapshot.status
                if snapshot.end is not None:
                    yield snapshot.end
                    return
            if feed.failure is not None:
                yield sse("error", {"detail": feed.failure})
                return
            left = deadline - loop.time()
            if left <= 0:
                yield f": this stream's lifetime is over: reconnect\nretry: {RECONNECT_MS}\n\n"
                return
            try:
                async with asyncio.timeout(min(HEARTBEAT_S, left)):
                    await changed.wait()
            except TimeoutError:
                if left > HEARTBEAT_S:
                    yield ": keep-alive\n\n"

    async def _poll(self, feed: _Feed, tenant: str, job_id: str) -> None:
        version = -1
        try:
            while True:
                async with self._sessions() as session:
                    job = await repo.get_job(session, job_id=job_id, tenant=tenant)
                    self._metrics.inc("duplex_sse_polls_total",
                                      "Database polls of watched jobs (one per job, not per stream)")
                    if job is None:
                        feed.publish(failure="job not found")
                        return
                    if job.version != version:
                        version = job.version
                        snapshot = _snapshot(job, await repo.list_attempts(session, job_id))
                        feed.publish(snapshot)
                        if snapshot.end is not None:
                            return
                await asyncio.sleep(POLL_S)
        except Exception:
            log.exception("a job's event feed failed", extra={"job_id": job_id})
            feed.publish(failure="the job's events could not be read; reconnect")


_PLAN_EVENTS = {"plan_improved": "plan_improved", "plan_proposed": "plan_proposed"}
"""Diagnostic codes of an improvement attempt (``app.pipeline.improve``) and the event each
adds after the attempt's own frame."""


def _frames(job: Job, attempt: Attempt) -> str:
    """The attempt's frame, and a ``plan_improved`` or ``plan_proposed`` event when it
    replaced the job's plan or proposed one."""
    frame = sse("attempt", attempt_out(attempt), f"{job.id}-a{attempt.seq}")
    for d in attempt.diagnostics:
        event = _PLAN_EVENTS.get(d.code)
        if event is not None and attempt.plan is not None:
            frame += sse(event, {"attempt": attempt.seq, "cost": len(attempt.plan)
                                 if attempt.validation is None else attempt.validation.get("cost"),
                                 "config": (attempt.planner_output or {}).get("config"),
                                 "message": d.message}, f"{job.id}-a{attempt.seq}-{event}")
    return frame


def _snapshot(job: Job, attempts: Sequence[Attempt]) -> JobSnapshot:
    frames = tuple(_frames(job, a) for a in attempts)
    # A succeeded job whose plan is being improved is not done changing: the stream goes on.
    improving = (job.improvement or {}).get("state") == "running"
    final = JobStatus(job.status).is_final and not improving
    return JobSnapshot(
        version=job.version, attempts=frames,
        status=sse("status", job_out(job, attempts=len(frames)), f"{job.id}-v{job.version}"),
        end=sse("end", {"status": str(job.status)}) if final else None)


class EventStreamResponse(StreamingResponse):
    """An SSE response that gives its stream's slot back, and leaves its job's feed, however it
    ends: finished, the client gone (Starlette cancels the sending), or never started."""

    def __init__(self, events: AsyncGenerator[str, None], lease: StreamLease) -> None:
        super().__init__(events, media_type="text/event-stream",
                         headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
        self.events, self.lease = events, lease

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self.lease.release()
            # A body cancelled while it waited at a ``yield`` would leave its feed only when
            # collected: close it now.
            await self.events.aclose()
