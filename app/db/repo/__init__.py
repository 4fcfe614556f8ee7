"""Repository functions: every read and write the service and the workers make.

Use them as ``from app.db import repo; await repo.create_job(session, ...)``. One module per
subject: ``jobs`` (the INSERT and the state changes), ``job_reads``, ``job_finish`` (the final
UPDATE), ``job_progress`` (execution reports), ``history`` (appends and reads) with
``history_rows`` (its rows as values), ``keys``,
``domains``; ``finish_with_history`` is PostgreSQL's one-statement finish, which only
``app.pipeline.store`` chooses.

Each function is written once, synchronously, on a ``Session``, and made a repository function
by ``function.repo_function`` (or ``row_writer``): awaited with an ``AsyncSession`` it runs
there; ``f.sync`` is the same work for a whole synchronous transaction
(``app.db.unit_of_work.Transactions``), as the fast path's writes run. Each takes keyword
arguments, does one thing, and leaves committing to the caller (one transaction per request or
per worker step). Rules they keep:

- ORM or Core: ORM objects for the rows a caller holds, Core statements for the rest. Every
  read returns model objects; the inserts that hand their new row back (``create_job``,
  ``add_domain``, ``create_api_key``) add an object and flush, and ``delete_domain`` deletes the
  one it read. Every other write is a Core statement with plain values: the job state changes
  and ``revoke_api_key`` (conditional UPDATE ... RETURNING) and the history appends (INSERT of
  ``history_rows``' dicts), whose rows no caller holds as objects and where the ORM's unit of
  work costs more than the statement (perf/RESULTS.md).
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

from app.db.repo.domains import (
    DomainTexts,
    add_domain,
    add_domain_version,
    delete_domain,
    get_domain,
    get_domain_texts,
    get_domain_version,
    list_domains,
)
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
    list_plan_attempts,
    list_revisions,
    list_webhook_deliveries,
)
from app.db.repo.history_rows import pddl_sha256
from app.db.repo.job_finish import ImprovementStart, finish_job
from app.db.repo.job_improve import (
    accept_proposal,
    end_improvement,
    expired_improvements,
    interrupt_improvement,
    propose_plan,
    record_bound,
    renew_improvement,
    replace_plan,
    start_improvement,
    take_over_improvement,
    update_improvement,
)
from app.db.repo.job_progress import record_execution
from app.db.repo.job_reads import (
    MAX_PAGE_SIZE,
    JobPage,
    find_job_by_idempotency_key,
    get_job,
    list_jobs,
    load_job,
    stale_jobs,
)
from app.db.repo.jobs import (
    claim_job,
    create_job,
    end_crashed_claim,
    fail_crashed_job,
    record_progress,
    release_job,
    release_running_jobs,
    renew_lease,
    request_cancel,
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
    "DomainTexts",
    "ImprovementStart",
    "JobPage",
    "accept_proposal",
    "add_attempt",
    "add_diagnostics",
    "add_domain",
    "add_domain_version",
    "add_llm_call",
    "add_revision",
    "add_webhook_delivery",
    "claim_job",
    "count_attempts",
    "create_api_key",
    "create_job",
    "delete_domain",
    "end_crashed_claim",
    "end_improvement",
    "expired_improvements",
    "fail_crashed_job",
    "find_api_key",
    "find_job_by_idempotency_key",
    "find_revision_by_text",
    "finish_job",
    "get_domain",
    "get_domain_texts",
    "get_domain_version",
    "get_job",
    "has_active_api_keys",
    "hash_secret",
    "interrupt_improvement",
    "list_api_keys",
    "list_attempts",
    "list_domains",
    "list_job_diagnostics",
    "list_jobs",
    "list_plan_attempts",
    "list_revisions",
    "list_webhook_deliveries",
    "load_job",
    "pddl_sha256",
    "propose_plan",
    "record_bound",
    "record_execution",
    "record_progress",
    "release_job",
    "release_running_jobs",
    "renew_improvement",
    "renew_lease",
    "replace_plan",
    "request_cancel",
    "revoke_api_key",
    "stale_jobs",
    "start_improvement",
    "take_over_improvement",
    "update_improvement",
]
