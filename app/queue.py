"""Where failed fast-path jobs wait for the slow system.

Two implementations of one small interface: arq on Redis (workers scale out across machines) and
an in-process queue (the embedded default, no ``REDIS_URL``) that runs the same job function in
the API process with bounded concurrency. The database, not the queue, is the source of truth: a
lost message is found again by the sweeper.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Awaitable, Callable
from typing import Protocol

log = logging.getLogger("duplex.queue")

SLOW_JOB_FUNCTION = "slow_job"


class JobQueue(Protocol):
    kind: str

    async def enqueue(self, job_id: str, *, key: str | None = None) -> bool:
        """Queue the job; False when the queue cannot be reached (the sweeper retries).

        ``key`` (default: the job id) makes the enqueue idempotent: a second enqueue with the
        same key while the first is still queued or running is a no-op. The sweeper passes a
        key per job version, so a job whose entry is stuck with a dead worker gets a new one.
        """

    async def ping(self) -> bool: ...

    async def depth(self) -> int | None: ...

    async def close(self) -> None: ...


class ArqQueue:
    kind = "redis"

    def __init__(self, pool: object) -> None:
        self._pool = pool

    @classmethod
    async def connect(cls, redis_url: str) -> ArqQueue:
        from arq import create_pool
        from arq.connections import RedisSettings

        settings = RedisSettings.from_dsn(redis_url)
        settings.conn_retries = 0
        pool = await create_pool(settings)
        return cls(pool)

    async def enqueue(self, job_id: str, *, key: str | None = None) -> bool:
        try:
            # _job_id makes the enqueue idempotent: a key already queued is not queued twice
            # (arq answers None then, which is still "queued").
            await self._pool.enqueue_job(SLOW_JOB_FUNCTION, job_id,  # type: ignore[attr-defined]
                                         _job_id=key or job_id)
            return True
        except Exception as exc:  # OSError or redis's own tree: all mean "not queued now"
            log.warning("enqueue failed, the sweeper will retry",
                        extra={"job_id": job_id, "error": f"{type(exc).__name__}: {exc}"})
            return False

    async def ping(self) -> bool:
        try:
            return bool(await self._pool.ping())  # type: ignore[attr-defined]
        except Exception:
            return False

    async def depth(self) -> int | None:
        try:
            from arq.constants import default_queue_name

            return int(await self._pool.zcard(default_queue_name))  # type: ignore[attr-defined]
        except Exception:
            return None

    async def close(self) -> None:
        await self._pool.aclose()  # type: ignore[attr-defined]


class InProcessQueue:
    """Runs ``handler(job_id)`` as asyncio tasks here, at most ``concurrency`` at once."""

    kind = "in-process"

    def __init__(self, handler: Callable[[str], Awaitable[object]], concurrency: int) -> None:
        self._handler = handler
        self._slots = asyncio.Semaphore(concurrency)
        self._tasks: dict[str, asyncio.Task[None]] = {}
        self._closing = False

    async def enqueue(self, job_id: str, *, key: str | None = None) -> bool:
        # One process, one task per job: the job id alone is the idempotency key here.
        if self._closing:
            return False
        if job_id in self._tasks and not self._tasks[job_id].done():
            return True
        self._tasks[job_id] = asyncio.create_task(self._run(job_id), name=f"slow-job-{job_id}")
        return True

    async def _run(self, job_id: str) -> None:
        async with self._slots:
            if self._closing:
                return
            try:
                await self._handler(job_id)
            except asyncio.CancelledError:
                raise
            except Exception:
                log.exception("slow job crashed; the sweeper will retry", extra={"job_id": job_id})
        self._tasks.pop(job_id, None)

    async def ping(self) -> bool:
        return not self._closing

    async def depth(self) -> int | None:
        return sum(1 for t in self._tasks.values() if not t.done())

    async def close(self) -> None:
        """Stop: running jobs are cancelled after their current await; the sweeper resumes them
        (their lease expires or was released)."""
        self._closing = True
        tasks = [t for t in self._tasks.values() if not t.done()]
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
