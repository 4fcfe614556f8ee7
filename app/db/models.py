"""ORM models: the service's tables, portable between SQLite and PostgreSQL.

A job's history is append-only: attempts, LLM calls, diagnostics, problem revisions and webhook
deliveries are inserted, never updated. Only the ``jobs`` row changes (its status, lease and
result), and every change bumps ``jobs.version`` (the ETag) and ``updated_at``.

Portable choices: ids are 32-char hex strings made in Python (no database sequence or UUID type);
JSON is ``sqlalchemy.JSON`` (JSON on PostgreSQL, text on SQLite); timestamps are aware UTC
(``UTCDateTime``); enumerations are strings guarded by CHECK constraints.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any
from uuid import uuid4

from sqlalchemy import (
    JSON,
    Boolean,
    CheckConstraint,
    Float,
    ForeignKey,
    Index,
    Integer,
    MetaData,
    String,
    Text,
    UniqueConstraint,
    false,
    text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

from app.db.enums import (
    AttemptOutcome,
    Extractor,
    FailureReason,
    JobStatus,
    RoundKind,
    System,
    check_in,
)
from app.db.types import StrEnumType, UTCDateTime, utcnow

# Named constraints: alembic needs names to alter constraints in SQLite batch mode, and the
# same names on both backends keep autogenerate comparisons exact.
NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}

ID_LENGTH = 32
"""uuid4().hex"""
TENANT_LENGTH = 128
DOMAIN_ID_LENGTH = 128
SHA256_HEX_LENGTH = 64

# SQL NULL for a Python None (sqlalchemy.JSON would otherwise store the JSON literal 'null',
# and "IS NULL" would not find it).
JSONValue = JSON(none_as_null=True)


def new_id() -> str:
    """Return a fresh 32-char hex id."""
    return uuid4().hex


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING_CONVENTION)
    type_annotation_map = {datetime: UTCDateTime(), dict[str, Any]: JSONValue}


def _id_column() -> Mapped[str]:
    return mapped_column(String(ID_LENGTH), primary_key=True, default=new_id)


def _created_at() -> Mapped[datetime]:
    return mapped_column(UTCDateTime(), default=utcnow)


def _job_fk() -> Mapped[str]:
    return mapped_column(String(ID_LENGTH), ForeignKey("jobs.id", ondelete="CASCADE"), index=True)


def _attempt_fk() -> Mapped[str | None]:
    return mapped_column(
        String(ID_LENGTH), ForeignKey("attempts.id", ondelete="CASCADE"), index=True
    )


class ApiKey(Base):
    __tablename__ = "api_keys"

    id: Mapped[str] = _id_column()
    tenant: Mapped[str] = mapped_column(String(TENANT_LENGTH), index=True)
    name: Mapped[str] = mapped_column(String(200))
    key_hash: Mapped[str] = mapped_column(String(SHA256_HEX_LENGTH), unique=True)
    """sha256 hex of the secret; the secret itself is shown once and never stored."""
    prefix: Mapped[str] = mapped_column(String(8))
    """The secret's first 8 characters, to tell keys apart in listings."""
    is_admin: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    created_at: Mapped[datetime] = _created_at()
    revoked_at: Mapped[datetime | None]


class Job(Base):
    __tablename__ = "jobs"
    __table_args__ = (
        UniqueConstraint("tenant", "idempotency_key"),
        Index("ix_jobs_tenant_status_created_at", "tenant", "status", "created_at"),
        Index("ix_jobs_tenant_domain_id", "tenant", "domain_id"),
        # The keyset pagination order of GET /v1/jobs without filters.
        Index("ix_jobs_tenant_created_at_id", "tenant", "created_at", "id"),
        # The sweeper's scan: queued jobs and running ones whose lease ran out.
        Index("ix_jobs_status_lease_expires_at", "status", "lease_expires_at"),
        CheckConstraint(check_in("status", JobStatus), name="status"),
        CheckConstraint(f"system IS NULL OR {check_in('system', System)}", name="system"),
        CheckConstraint(f"failure_reason IS NULL OR {check_in('failure_reason', FailureReason)}",
                        name="failure_reason"),
        CheckConstraint("rounds_used >= 0", name="rounds_used"),
        CheckConstraint("version >= 1", name="version"),
        CheckConstraint("plan_revision >= 1", name="plan_revision"),
    )

    id: Mapped[str] = _id_column()
    tenant: Mapped[str] = mapped_column(String(TENANT_LENGTH))
    domain_id: Mapped[str] = mapped_column(String(DOMAIN_ID_LENGTH))
    domain_version: Mapped[int | None] = mapped_column(Integer)
    """The registered domain's version the job was planned with; None for a built-in domain
    (its version is the deployment's) and for jobs from before versions were kept."""
    domain_version_id: Mapped[str | None] = mapped_column(String(ID_LENGTH))
    """``domain_versions.id`` of that version. No foreign key: a job outlives its domain, and an
    id whose row is gone reads as "no longer registered"."""
    task: Mapped[str] = mapped_column(Text)
    observation: Mapped[Any | None] = mapped_column(JSONValue)
    """Text or structured facts, as the client sent them."""
    options: Mapped[dict[str, Any]] = mapped_column(JSONValue, default=dict)
    status: Mapped[JobStatus] = mapped_column(StrEnumType(JobStatus), default=JobStatus.QUEUED)
    system: Mapped[System | None] = mapped_column(StrEnumType(System))
    """Which system solved the job (or produced its last attempt); None before any attempt."""
    failure_reason: Mapped[FailureReason | None] = mapped_column(StrEnumType(FailureReason, 64))
    failure_message: Mapped[str | None] = mapped_column(Text)
    repair_skipped: Mapped[str | None] = mapped_column(Text)
    """Why no repair ran for a failed job (no slow model, no round left); None when one ran."""
    plan: Mapped[list[str] | None] = mapped_column(JSONValue)
    plan_words: Mapped[list[str] | None] = mapped_column(JSONValue)
    plan_cost: Mapped[float | None] = mapped_column(Float)
    corroborated: Mapped[bool | None] = mapped_column(Boolean)
    """The plan holds on a complete second reading too; False: that reading was incomplete or
    disagreed; None: no second reading ran (the rules or the ground truth read the task)."""
    planner_config: Mapped[str | None] = mapped_column(String(64))
    rounds_used: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    crashes: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    """Claims by the slow system not (yet) ended in order: each claim adds one, a job handed
    back after a transient fault or at shutdown takes it back. At ``max_job_crashes`` handlings
    that raised or whose worker died, the job fails with ``internal_error``."""
    idempotency_key: Mapped[str | None] = mapped_column(String(255))
    webhook_url: Mapped[str | None] = mapped_column(Text)
    webhook_secret: Mapped[str | None] = mapped_column(Text)
    """Kept in clear: the worker needs it to HMAC-sign the delivery."""
    lease_owner: Mapped[str | None] = mapped_column(String(128))
    lease_expires_at: Mapped[datetime | None]
    cancel_requested: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    progress: Mapped[dict[str, Any] | None] = mapped_column(JSONValue)
    """The last execution report (``POST /v1/jobs/{id}/progress``); None before any."""
    plan_lower_bound: Mapped[float | None] = mapped_column(Float)
    """No plan of the job's problem costs less (an optimal search's f-bound or proof)."""
    plan_optimal: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    """True only once a search proved ``plan_cost`` minimal."""
    plan_revision: Mapped[int] = mapped_column(Integer, default=1, server_default="1")
    """1 for the job's first plan, one more each time another plan replaced it."""
    improvement: Mapped[dict[str, Any] | None] = mapped_column(JSONValue)
    """The background improvement's state (``app.pipeline.improve``); None: none started."""
    proposed_plan: Mapped[dict[str, Any] | None] = mapped_column(JSONValue)
    """A cheaper plan found after progress was reported, offered rather than put in place."""
    version: Mapped[int] = mapped_column(Integer, default=1, server_default="1")
    """Bumped on every change of this row; the job's ETag."""
    created_at: Mapped[datetime] = _created_at()
    updated_at: Mapped[datetime] = _created_at()
    started_at: Mapped[datetime | None]
    finished_at: Mapped[datetime | None]


class ProblemRevision(Base):
    __tablename__ = "problem_revisions"
    __table_args__ = (
        UniqueConstraint("job_id", "seq"),
        Index("ix_problem_revisions_job_id_sha256", "job_id", "sha256"),
    )

    id: Mapped[str] = _id_column()
    job_id: Mapped[str] = _job_fk()
    seq: Mapped[int] = mapped_column(Integer)
    parent_id: Mapped[str | None] = mapped_column(
        String(ID_LENGTH), ForeignKey("problem_revisions.id", ondelete="CASCADE")
    )
    source: Mapped[str] = mapped_column(String(64))
    """"mapper", "deterministic_repair", "repair_round_N", ..."""
    round: Mapped[int] = mapped_column(Integer, default=0)
    pddl: Mapped[str] = mapped_column(Text)
    sha256: Mapped[str] = mapped_column(String(SHA256_HEX_LENGTH))
    """Of ``pddl``: a repeated revision means the repair loop makes no progress."""
    created_at: Mapped[datetime] = _created_at()


class Attempt(Base):
    __tablename__ = "attempts"
    __table_args__ = (
        UniqueConstraint("job_id", "seq"),
        CheckConstraint(check_in("system", System), name="system"),
        CheckConstraint(check_in("outcome", AttemptOutcome), name="outcome"),
        CheckConstraint(check_in("kind", RoundKind), name="kind"),
        CheckConstraint(f"extractor IS NULL OR {check_in('extractor', Extractor)}",
                        name="extractor"),
        CheckConstraint(f"failure_reason IS NULL OR {check_in('failure_reason', FailureReason)}",
                        name="failure_reason"),
    )

    id: Mapped[str] = _id_column()
    job_id: Mapped[str] = _job_fk()
    seq: Mapped[int] = mapped_column(Integer)
    """1, 2, ... within the job, in the order the attempts were made."""
    system: Mapped[System] = mapped_column(StrEnumType(System))
    round: Mapped[int] = mapped_column(Integer, default=0)
    """0 for the fast system, 1.. for the slow system's rounds."""
    kind: Mapped[RoundKind] = mapped_column(StrEnumType(RoundKind, 32))
    extractor: Mapped[Extractor | None] = mapped_column(StrEnumType(Extractor, 32))
    model: Mapped[str | None] = mapped_column(String(200))
    extraction: Mapped[Any | None] = mapped_column(JSONValue)
    checked_extraction: Mapped[Any | None] = mapped_column(JSONValue)
    planner_outcome: Mapped[str | None] = mapped_column(String(32))
    planner_output: Mapped[dict[str, Any] | None]
    """stdout, stderr, message, exit code, times."""
    plan: Mapped[list[str] | None] = mapped_column(JSONValue)
    validation: Mapped[dict[str, Any] | None]
    outcome: Mapped[AttemptOutcome] = mapped_column(StrEnumType(AttemptOutcome))
    failure_reason: Mapped[FailureReason | None] = mapped_column(StrEnumType(FailureReason, 64))
    failure_message: Mapped[str | None] = mapped_column(Text)
    plan_words: Mapped[list[str] | None] = mapped_column(JSONValue)
    """The plan in plain words, as the glossary says it."""
    revision_id: Mapped[str | None] = mapped_column(
        String(ID_LENGTH), ForeignKey("problem_revisions.id", ondelete="SET NULL"), index=True
    )
    started_at: Mapped[datetime] = _created_at()
    finished_at: Mapped[datetime] = _created_at()
    timings: Mapped[dict[str, Any] | None]
    corroboration: Mapped[dict[str, Any] | None]
    """The model's extraction beside the offline reading (``Corroboration.to_json``)."""

    revision: Mapped[ProblemRevision | None] = relationship(lazy="raise")
    llm_calls: Mapped[list[LlmCall]] = relationship(
        lazy="raise", order_by=lambda: [LlmCall.created_at, LlmCall.id], viewonly=True
    )
    diagnostics: Mapped[list[DiagnosticRow]] = relationship(
        lazy="raise",
        order_by=lambda: [DiagnosticRow.created_at, DiagnosticRow.seq],
        viewonly=True,
    )


class LlmCall(Base):
    __tablename__ = "llm_calls"

    id: Mapped[str] = _id_column()
    job_id: Mapped[str] = _job_fk()
    attempt_id: Mapped[str | None] = _attempt_fk()
    purpose: Mapped[str] = mapped_column(String(32))
    """"extract", "repair", ..."""
    model: Mapped[str] = mapped_column(String(200))
    base_url: Mapped[str] = mapped_column(Text)
    messages: Mapped[Any] = mapped_column(JSONValue)
    response_format: Mapped[str | None] = mapped_column(String(32))
    """The structured-output mode used: "json_schema", "json_object" or "text"."""
    raw_response: Mapped[str | None] = mapped_column(Text)
    parsed: Mapped[Any | None] = mapped_column(JSONValue)
    parse_error: Mapped[str | None] = mapped_column(Text)
    prompt_tokens: Mapped[int | None] = mapped_column(Integer)
    completion_tokens: Mapped[int | None] = mapped_column(Integer)
    latency_s: Mapped[float | None] = mapped_column(Float)
    retries: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    status_code: Mapped[int | None] = mapped_column(Integer)
    error: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[datetime] = _created_at()


class DiagnosticRow(Base):
    """One ``app.planning.model.diagnostics.Diagnostic`` as stored (the name avoids the clash)."""

    __tablename__ = "diagnostics"

    id: Mapped[str] = _id_column()
    job_id: Mapped[str] = _job_fk()
    attempt_id: Mapped[str | None] = _attempt_fk()
    seq: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    """Order within one ``add_diagnostics`` batch (they share ``created_at``)."""
    level: Mapped[int] = mapped_column(Integer)
    code: Mapped[str] = mapped_column(String(64))
    severity: Mapped[str] = mapped_column(String(16))
    message: Mapped[str] = mapped_column(Text)
    subject: Mapped[Any | None] = mapped_column(JSONValue)
    suggest: Mapped[list[str] | None] = mapped_column(JSONValue)
    """Facts whose addition would remove the cause (Level-3 root causes); None: no suggestion."""
    created_at: Mapped[datetime] = _created_at()


class Domain(Base):
    """A domain registered through the API (built-ins live in ``domains/``, not here).

    Its id is unique within its tenant and among shared domains, never across them: for a
    tenant, its own private domain wins over a shared one of the same id."""

    __tablename__ = "domains"
    __table_args__ = (
        UniqueConstraint("tenant", "id"),
        # A UNIQUE constraint takes NULL tenants for distinct: shared ids need their own index.
        Index("uq_domains_shared_id", "id", unique=True,
              sqlite_where=text("tenant IS NULL"), postgresql_where=text("tenant IS NULL")),
    )

    row_id: Mapped[str] = _id_column()
    id: Mapped[str] = mapped_column(String(DOMAIN_ID_LENGTH))
    """The domain id clients name, per tenant."""
    tenant: Mapped[str | None] = mapped_column(String(TENANT_LENGTH))
    """None: visible to every tenant."""
    title: Mapped[str] = mapped_column(String(200))
    pddl: Mapped[str] = mapped_column(Text)
    yaml: Mapped[str] = mapped_column(Text)
    """``pddl`` and ``yaml`` are those of the newest version, ``version``."""
    version: Mapped[int] = mapped_column(Integer, default=1, server_default="1")
    created_at: Mapped[datetime] = _created_at()
    created_by: Mapped[str | None] = mapped_column(String(TENANT_LENGTH))


class DomainVersion(Base):
    """One version of a registered domain's texts, kept so that a job re-runs on the version
    it was planned with (``jobs.domain_version_id``). Version 1 is the registration; each
    ``PUT /v1/domains/{id}`` adds the next. Deleted with its domain."""

    __tablename__ = "domain_versions"
    __table_args__ = (
        UniqueConstraint("domain_row_id", "version"),
        CheckConstraint("version >= 1", name="version"),
    )

    id: Mapped[str] = _id_column()
    domain_row_id: Mapped[str] = mapped_column(
        String(ID_LENGTH), ForeignKey("domains.row_id", ondelete="CASCADE"))
    version: Mapped[int] = mapped_column(Integer)
    title: Mapped[str] = mapped_column(String(200))
    pddl: Mapped[str] = mapped_column(Text)
    yaml: Mapped[str] = mapped_column(Text)
    created_at: Mapped[datetime] = _created_at()
    created_by: Mapped[str | None] = mapped_column(String(TENANT_LENGTH))


class WebhookDelivery(Base):
    __tablename__ = "webhook_deliveries"

    id: Mapped[str] = _id_column()
    job_id: Mapped[str] = _job_fk()
    url: Mapped[str] = mapped_column(Text)
    attempt_no: Mapped[int] = mapped_column(Integer)
    status_code: Mapped[int | None] = mapped_column(Integer)
    error: Mapped[str | None] = mapped_column(Text)
    payload_sha256: Mapped[str] = mapped_column(String(SHA256_HEX_LENGTH))
    created_at: Mapped[datetime] = _created_at()
