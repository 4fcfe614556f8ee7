"""Running slow jobs, for every process that does: the job handler (``handle_slow_job``), its
one retry backoff (``retry_delay``, ``run_with_retries``), and the one sweeper (``sweep``,
``sweep_forever``) for the API's in-process worker and the arq workers alike."""

from __future__ import annotations

import asyncio
import contextlib
import logging

from sqlalchemy.exc import DBAPIError, InterfaceError, OperationalError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.db.enums import JobStatus
from app.db.repo.jobs import end_crashed_claim, fail_crashed_job
from app.logging_setup import job_id_var
from app.pipeline.slow import SlowContext, TransientJobError, run_slow_job
from app.queue import JobQueue

log = logging.getLogger("duplex.jobs")

MAX_TRANSIENT_TRIES = 4
DEFAULT_MAX_JOB_CRASHES = 3
"""``DUPLEX_MAX_JOB_CRASHES``'s default, for callers without settings (the benchmark)."""
QUEUED_GRACE_S = 5.0
"""A queued job untouched this long has lost its queue entry (a fresh one is being enqueued)."""
MAX_RETRY_DELAY_S = 30


def retry_delay(try_no: int) -> int:
    """Seconds to wait before try ``try_no + 1`` of a job whose try ``try_no`` hit a transient
    fault: the one backoff of the in-process queue, the arq workers and the benchmark."""
    return int(min(2 ** try_no, MAX_RETRY_DELAY_S))


async def handle_slow_job(ctx: SlowContext, job_id: str, *, owner: str, try_no: int,
                          max_crashes: int = DEFAULT_MAX_JOB_CRASHES) -> bool:
    """Run the slow system on a job. Returns True when the caller should retry later (a
    transient fault, and tries are left); the job is then back in the queue, unleased.

    A handling that raises anything else is a crash: the job goes back to the queue with the
    crash counted, and the ``max_crashes``-th crash (a worker that died counts too, at the next
    dispatch) ends it failed with ``internal_error``, never to be dispatched again."""
    job_id_var.set(job_id)
    try:
        if not await _fail_if_crashed_out(ctx, job_id, max_crashes):
            await run_slow_job(ctx, job_id, owner=owner)
        return False
    except TransientJobError as exc:
        async with ctx.sessions() as session:
            if try_no >= MAX_TRANSIENT_TRIES:
                await repo.finish_job(
                    session, job_id=job_id, owner=owner, status=JobStatus.FAILED,
                    failure_reason=exc.reason,
                    failure_message=f"the slow model kept failing ({try_no} tries): {exc}",
                )
                await session.commit()
                if ctx.notify is not None:
                    await ctx.notify(job_id)
                return False
            await repo.release_job(session, job_id=job_id, owner=owner)
            await session.commit()
        log.warning("transient fault, will retry", extra={"job_id": job_id, "error": str(exc)})
        return True
    except DBAPIError as exc:
        if not exc.connection_invalidated and not isinstance(exc, OperationalError | InterfaceError):
            await _crashed(ctx, job_id, owner=owner, max_crashes=max_crashes, error=exc)
            return False
        # The database went away mid-job. Nothing half-written stays (each round is one
        # transaction); try to hand the job back, else its lease runs out and the sweeper does.
        log.warning("database connection lost, will retry",
                    extra={"job_id": job_id, "error": type(exc).__name__})
        with contextlib.suppress(DBAPIError, OSError):
            async with ctx.sessions() as session:
                await repo.release_job(session, job_id=job_id, owner=owner)
                await session.commit()
        return try_no < MAX_TRANSIENT_TRIES
    except Exception as exc:  # a bug, or data no step can handle: it would recur every time
        await _crashed(ctx, job_id, owner=owner, max_crashes=max_crashes, error=exc)
        return False


async def run_with_retries(ctx: SlowContext, job_id: str, *, owner: str,
                           max_crashes: int = DEFAULT_MAX_JOB_CRASHES) -> None:
    """Handle the job here until it needs no retry, waiting ``retry_delay`` between tries (the
    in-process queue and the benchmark; arq workers defer a retry through arq instead)."""
    try_no = 1
    while await handle_slow_job(ctx, job_id, owner=owner, try_no=try_no,
                                max_crashes=max_crashes):
        await asyncio.sleep(retry_delay(try_no))
        try_no += 1


async def _fail_if_crashed_out(ctx: SlowContext, job_id: str, max_crashes: int) -> bool:
    """End the job failed, before any work, when ``max_crashes`` claims of it ended without an
    outcome (their workers died mid-job); True when it did."""
    message = (f"the slow system's handling of this job stopped without an outcome "
               f"{max_crashes} times (its worker died or lost the job); it is not retried")
    async with ctx.sessions() as session:
        failed = await fail_crashed_job(session, job_id=job_id, max_crashes=max_crashes,
                                        failure_message=message)
        await session.commit()
    if not failed:
        return False
    log.error("job failed: its handling crashed too often", extra={"job_id": job_id})
    if ctx.notify is not None:
        await ctx.notify(job_id)
    return True


async def _crashed(ctx: SlowContext, job_id: str, *, owner: str, max_crashes: int,
                   error: Exception) -> None:
    """Count the crash of this handling: back to the queue, or failed at ``max_crashes``."""
    log.error("slow job crashed", exc_info=error, extra={"job_id": job_id})
    # Only the error's type: its text may quote SQL, parameters or the very text that failed.
    message = (f"the slow system crashed on this job {max_crashes} times (last: "
               f"{type(error).__name__}); it is not retried. The service log has the details.")
    try:
        async with ctx.sessions() as session:
            status = await end_crashed_claim(session, job_id=job_id, owner=owner,
                                             max_crashes=max_crashes, failure_message=message)
            await session.commit()
    except Exception:  # the database too: the claim stays counted, and its lease runs out
        log.exception("could not record the crash", extra={"job_id": job_id})
        return
    if status is JobStatus.FAILED and ctx.notify is not None:
        await ctx.notify(job_id)


async def sweep(sessions: async_sessionmaker[AsyncSession], queue: JobQueue, *,
                queued_grace_s: float = QUEUED_GRACE_S) -> int:
    """Re-enqueue jobs queued with no live queue entry, and running ones whose lease expired.
    Enqueueing is idempotent, so a job still in the queue is not run twice. Returns the count."""
    async with sessions() as session:
        jobs = await repo.stale_jobs(session, queued_grace_s=queued_grace_s)
        found = [(j.id, j.version) for j in jobs]
    count = 0
    for job_id, version in found:
        # A key per job version: the entry of a worker killed mid-job stays "in progress" in
        # arq until its job timeout, and re-enqueueing under the same key would be a no-op.
        # Two live entries for one job are harmless: the database lease lets one run it.
        if await queue.enqueue(job_id, key=f"{job_id}:v{version}"):
            count += 1
    if count:
        log.info("sweeper re-enqueued jobs", extra={"count": count})
    return count


async def sweep_forever(sessions: async_sessionmaker[AsyncSession], queue: JobQueue, *,
                        interval_s: float, sweep_first: bool = True) -> None:
    """Sweep every ``interval_s`` until cancelled (``sweep_first``: at once, else after the
    first interval). A failed sweep is logged and the next one tries again."""
    # A loop rather than an arq cron job: a cron fires on fixed wall-clock seconds, and the
    # interval is configuration (tests and small deployments sweep every second or two).
    if not sweep_first:
        await asyncio.sleep(interval_s)
    while True:
        try:
            await sweep(sessions, queue)
        except Exception:  # Redis or the database gone for a moment: try again next time
            log.exception("sweep failed")
        await asyncio.sleep(interval_s)


async def release_orphans(sessions: async_sessionmaker[AsyncSession]) -> int:
    """Embedded mode: this process is the only worker, so at start-up every running job belongs
    to a previous run of it. Put them back in the queue."""
    async with sessions() as session:
        count = await repo.release_running_jobs(session)
        await session.commit()
    return count
