"""Repository functions: every read and write the service and the workers make.

Use them as ``from app.db import repo; await repo.create_job(session, ...)``; they live in
``jobs``, ``history``, ``keys`` and ``domains`` by subject.

Each takes an ``AsyncSession`` and keyword arguments, does one thing, and leaves committing to
the caller (one transaction per request or per worker step). The job state changes and the
history writes are written once, synchronously, in ``jobs_sync`` and ``history_sync``; the
names here are their ``AsyncSession`` forms (``bridge.on_async``), and the fast path runs the
synchronous ones whole in a worker thread (``app.db.transactions``). Rules they keep:

- Tenant scoping: the API's reads take ``tenant`` and never see another tenant's rows.
- Job state changes are single conditional UPDATE statements (claim, renew, finish, cancel):
  atomic on SQLite and PostgreSQL alike, no read-then-write race. Each bumps ``jobs.version``
  (the ETag) and ``updated_at``; a lease renewal, invisible to clients, bumps neither.
  These statements do not refresh Job objects already loaded: read the job again (``get_job``
  re-reads from the database) to see the new state.
- History (attempts, revisions, LLM calls, diagnostics, deliveries) is only ever inserted.
- Time comes from ``now`` where given (tests move the clock), else the UTC wall clock.
"""

from __future__ import annotations

from app.db.repo.domains import add_domain, delete_domain, get_domain, list_domains
from app.db.repo.history import (
    add_attempt,
    add_diagnostics,
    add_llm_call,
    add_revision,
    add_webhook_delivery,
    count_attempts,
    find_revision_by_text,
    list_attempts,
    list_job_diagnostics,
    list_revisions,
    list_webhook_deliveries,
    pddl_sha256,
)
from app.db.repo.jobs import (
    MAX_PAGE_SIZE,
    JobPage,
    claim_job,
    create_job,
    find_job_by_idempotency_key,
    finish_job,
    get_job,
    list_jobs,
    load_job,
    record_progress,
    release_job,
    release_running_jobs,
    renew_lease,
    request_cancel,
    stale_jobs,
)
from app.db.repo.keys import (
    API_KEY_PREFIX,
    API_KEY_RANDOM_BYTES,
    create_api_key,
    find_api_key,
    has_active_api_keys,
    hash_secret,
    list_api_keys,
    revoke_api_key,
)

__all__ = [
    "API_KEY_PREFIX",
    "API_KEY_RANDOM_BYTES",
    "MAX_PAGE_SIZE",
    "JobPage",
    "add_attempt",
    "add_diagnostics",
    "add_domain",
    "add_llm_call",
    "add_revision",
    "add_webhook_delivery",
    "claim_job",
    "count_attempts",
    "create_api_key",
    "create_job",
    "delete_domain",
    "find_api_key",
    "find_job_by_idempotency_key",
    "find_revision_by_text",
    "finish_job",
    "get_domain",
    "get_job",
    "has_active_api_keys",
    "hash_secret",
    "list_api_keys",
    "list_attempts",
    "list_domains",
    "list_job_diagnostics",
    "list_jobs",
    "list_revisions",
    "list_webhook_deliveries",
    "load_job",
    "pddl_sha256",
    "record_progress",
    "release_job",
    "release_running_jobs",
    "renew_lease",
    "request_cancel",
    "revoke_api_key",
    "stale_jobs",
]
