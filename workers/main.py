"""arq worker for the slow system: ``duplex worker`` runs ``WorkerSettings``.

Jobs take a job id and load their own state; transient faults become ``Retry`` with the job
runner's backoff, a bad or unsolvable problem is job state in the database, never an arq retry.
The resources (``open_resources`` with arq's own pool as the queue) run the sweeper, which
re-enqueues jobs the queue lost (worker died, Redis restarted), every ``DUPLEX_SWEEP_INTERVAL_S``.
"""

from __future__ import annotations

import logging
import signal
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

from arq import Retry
from arq.connections import RedisSettings
from arq.worker import Worker
from redis.asyncio.retry import Retry as RedisRetry
from redis.backoff import ExponentialBackoff
from redis.exceptions import ConnectionError as RedisConnectionError
from redis.exceptions import TimeoutError as RedisTimeoutError

from app.config import Settings
from app.db.migrate import ensure_schema
from app.pipeline.jobs import MAX_TRANSIENT_TRIES, handle_slow_job, retry_delay
from app.queue import ArqQueue
from app.resources import Resources, Role, open_resources

T = TypeVar("T")

_SETTINGS = Settings()
log = logging.getLogger("duplex.worker")

REDIS_RETRY_CAP_S = 5.0
"""Longest wait between two tries to reach Redis again: how soon a worker notices it is back."""
# OSError too: a refused connect surfaces as one inside redis-py's connect retry.
_REDIS_ERRORS: tuple[type[Exception], ...] = (RedisConnectionError, RedisTimeoutError, OSError)
STOPPING_REDIS_TRIES = 3
"""Tries a Redis command gets once the worker is stopping: a shutdown ends, Redis or not."""


class RetryUntilStopping(RedisRetry):
    """redis-py's retry policy, but endless only while the worker runs. Once ``stopping`` is
    set (the worker got SIGTERM or SIGINT), a command gives up after ``STOPPING_REDIS_TRIES``
    failed tries. Otherwise arq's shutdown, which still talks to Redis, waits for a Redis that
    is down until someone sends SIGKILL."""

    __slots__ = ("stopping",)

    def __init__(self, backoff: ExponentialBackoff, errors: tuple[type[Exception], ...]) -> None:
        super().__init__(backoff, retries=-1, supported_errors=errors)  # type: ignore[arg-type]
        self.stopping = False

    def __deepcopy__(self, memo: dict[int, Any]) -> RetryUntilStopping:
        # redis-py deep-copies the policy it is given (with retry_on_error); one shared
        # instance is what lets ``stopping`` reach every connection. It holds no per-call state.
        return self

    async def call_with_retry(self, do: Callable[[], Awaitable[T]],
                              fail: Callable[[Any], Any]) -> T:
        failures = 0

        async def failed(error: Exception) -> None:
            # redis-py's loop calls this after each failed try; raising ends the loop.
            nonlocal failures
            failures += 1
            await fail(error)
            if self.stopping and failures >= STOPPING_REDIS_TRIES:
                raise error

        return await super().call_with_retry(do, failed)


async def startup(ctx: dict[str, Any]) -> None:
    # As the API's start-up: a worker on an old shared schema would write rows it cannot hold.
    await ensure_schema(_SETTINGS.database_url, migrations=_SETTINGS.migrations_dir)
    # The arq pool is arq's own: given, so the resources leave it open when they close.
    manager = open_resources(_SETTINGS, Role.WORKER, ArqQueue(ctx["redis"]))
    ctx["resources"] = await manager.__aenter__()
    ctx["resources_manager"] = manager


async def shutdown(ctx: dict[str, Any]) -> None:
    manager = ctx.pop("resources_manager", None)
    if manager is not None:
        await manager.__aexit__(None, None, None)


async def slow_job(ctx: dict[str, Any], job_id: str) -> str:
    resources: Resources = ctx["resources"]
    try_no = int(ctx.get("job_try", 1))
    retry = await handle_slow_job(resources.slow, job_id, owner=resources.instance_id,
                                  try_no=try_no, max_crashes=resources.settings.max_job_crashes)
    if retry:
        raise Retry(defer=retry_delay(try_no))
    return "done"


def _redis_settings(settings: Settings) -> RedisSettings:
    """Redis for a worker: while Redis is away, every command waits and retries (backoff capped
    at a few seconds) instead of failing. Without this arq's poll loop dies on the first refused
    connection and a Redis restart takes every worker down with it; with it the workers carry
    on where they were, and the sweeper re-enqueues what the API could not queue meanwhile."""
    redis_settings = RedisSettings.from_dsn(settings.redis_url or "redis://localhost:6379/0")
    redis_settings.retry = RetryUntilStopping(
        ExponentialBackoff(cap=REDIS_RETRY_CAP_S, base=0.1), _REDIS_ERRORS)
    redis_settings.retry_on_error = list(_REDIS_ERRORS)
    return redis_settings


def _job_timeout(settings: Settings) -> int:
    # A little above rounds x (LLM timeout with retries + planner limit).
    per_round = settings.llm_timeout_s * (settings.llm_max_retries + 1) \
        + settings.slow_planner_time_limit_s
    return int((settings.max_repair_rounds + 2) * per_round + 60)


class WorkerSettings:
    functions = [slow_job]
    on_startup = startup
    on_shutdown = shutdown
    redis_settings = _redis_settings(_SETTINGS)
    max_jobs = _SETTINGS.worker_concurrency
    job_timeout = _job_timeout(_SETTINGS)
    max_tries = MAX_TRANSIENT_TRIES + 1
    keep_result = 0
    allow_abort_jobs = True


def run_until_stopped(worker: Worker) -> None:
    """Run the arq worker until SIGTERM or SIGINT; then stop, even with Redis away. arq's own
    shutdown tells Redis the worker is gone before it runs ours (``shutdown``). When Redis
    cannot hear that (its health key expires by itself), ours runs here instead."""
    retry = worker.redis_settings.retry if worker.redis_settings else None

    def stopping(_signal: signal.Signals) -> None:
        if isinstance(retry, RetryUntilStopping):
            retry.stopping = True

    worker.on_stop = stopping
    try:
        worker.run()
    except _REDIS_ERRORS as exc:
        if not (isinstance(retry, RetryUntilStopping) and retry.stopping):
            raise
        log.warning("Redis was unreachable while the worker stopped: %s", exc)
        worker.loop.run_until_complete(shutdown(worker.ctx))
