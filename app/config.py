"""Service settings, read from the environment (``DUPLEX_`` prefix; ``DATABASE_URL`` and
``REDIS_URL`` without it, as container platforms set them)."""

from __future__ import annotations

import os
from enum import StrEnum
from pathlib import Path
from typing import Annotated

from pydantic import AliasChoices, Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from app.llm.client import LLMConfig
from app.llm.tokens import DEFAULT_MAX_COMPLETION_TOKENS
from app.planning import SolverLimits
from app.planning.improve import PlanQuality
from app.webhooks.address import AddressPolicy

BUILTIN_DOMAINS_DIR = Path(__file__).resolve().parents[1] / "domains"

FAST_LEASE_MARGIN_S = 60.0
"""What the fast path's lease adds to its LLM budget and planner limit: Level 1, the mapping,
the validation and the job's writes, which no budget bounds."""


class AuthMode(StrEnum):
    """Who may call the API (``DUPLEX_AUTH``); never decided by what the key table holds."""

    AUTO = "auto"
    """``none`` when the server binds a loopback address, ``keys`` otherwise (once, at start)."""
    KEYS = "keys"
    """Every API request needs a valid key: 401 otherwise, even while no key exists."""
    NONE = "none"
    """No key needed (the caller is the admin of tenant ``default``): loopback peers only."""


class Settings(BaseSettings):
    """The service's configuration, read once from the environment (the README's table lists
    every variable); frozen, and passed down rather than read again."""

    model_config = SettingsConfigDict(env_prefix="DUPLEX_", extra="ignore", frozen=True)

    database_url: str = Field(
        default="sqlite+aiosqlite:///./duplex.db",
        validation_alias=AliasChoices("DATABASE_URL", "DUPLEX_DATABASE_URL"),
    )
    redis_url: str | None = Field(
        default=None, validation_alias=AliasChoices("REDIS_URL", "DUPLEX_REDIS_URL")
    )
    domains_dir: Path = BUILTIN_DOMAINS_DIR
    migrations_dir: Path | None = None
    """Where the alembic migrations are, for an install without the source tree; unset: the
    tree's ``migrations/`` next to the package, else ``./migrations``."""
    cache_dir: Path | None = Field(default_factory=lambda: Path.home() / ".cache" / "duplex")
    """Remembers validated domains across restarts; empty to disable."""

    fast_llm_base_url: str | None = None
    fast_llm_model: str = "default"
    fast_llm_api_key: str | None = None
    slow_llm_base_url: str | None = None
    slow_llm_model: str = "default"
    slow_llm_api_key: str | None = None
    llm_timeout_s: float = Field(default=60.0, gt=0, le=600)
    llm_max_retries: int = Field(default=3, ge=0, le=10)
    llm_max_tokens: int = Field(default=DEFAULT_MAX_COMPLETION_TOKENS, ge=64, le=1_000_000)
    """The most ``max_tokens`` any call sends; each call derives its own from its schema and task
    size (``completion_token_bound``), at most this."""
    fast_budget_s: float = Field(default=60.0, gt=0, le=600)
    """The fast LLM call's whole time inside a request, every try included (the paper's
    per-call limit); a timed-out try is not repeated there."""

    max_repair_rounds: int = Field(default=4, ge=0, le=20)
    fast_planner_time_limit_s: float = Field(default=10.0, gt=0, le=600)
    """The fast path runs inside an HTTP request: its planner budget is short."""
    max_request_planner_time_limit_s: float = Field(default=30.0, gt=0, le=600)
    slow_planner_time_limit_s: float = Field(default=500.0, gt=0, le=3600)
    """The paper's planning budget, for the slow system."""
    planner_memory_limit_mb: int = Field(default=2048, ge=64, le=65536)
    planner_concurrency: int = Field(default_factory=lambda: os.cpu_count() or 1, ge=1, le=256)
    warm_translator: bool = True
    """Run the planner's translator in a warm helper that forks per solve (Linux with pidfd
    only); false: every planner component starts cold."""

    plan_quality: PlanQuality = PlanQuality.IMPROVE
    """What a job asks of its plan after the first, unless its request or domain says."""
    quality_budget_s: float = Field(default=10.0, gt=0, le=3600)
    """Wall seconds a job's background improvement may take, unless its request or domain says."""
    max_quality_budget_s: float = Field(default=120.0, gt=0, le=3600)
    """The most a request or a domain may give a job's improvement."""
    improvement_concurrency: int = Field(default=1, ge=1, le=64)
    """Improvement searches one process runs at once: a share of the planner slots, taken only
    while no first plan waits for one."""
    improvement_lease_s: float = Field(default=30.0, ge=1, le=3600)
    """How long a search's lease on its job lasts unrenewed (renewed every third of it): when
    its process dies, a sweeper takes the search over within this and one sweep interval."""

    max_body_bytes: int = Field(default=2_000_000, ge=1024)
    max_task_chars: int = Field(default=200_000, ge=100)
    """The task text and a text observation together, in characters: the rule extractor reads
    both as one text (a larger one is a 413). Sized for a large IPC problem said fact by fact
    (nomystery: 118 KB); the reader's cost is linear, ~1 s of CPU at the cap (perf/RESULTS.md)."""
    max_observation_chars: int = Field(default=200_000, ge=1000)
    """A structured observation (facts or a scene graph) as compact JSON, in characters (a
    larger one is a 413)."""
    max_wait_s: float = Field(default=60.0, ge=0, le=600)
    rate_limit_per_minute: int = Field(default=600, ge=1)
    sse_max_streams_per_key: int = Field(default=10, ge=1, le=10_000)
    """Open event streams (``GET /v1/jobs/{id}/events``) one API key, or one client address
    without a key, may hold in this process; one more is a 429 with Retry-After."""
    sse_max_streams: int = Field(default=100, ge=1, le=100_000)
    """Open event streams this process holds, all callers together; one more is a 429."""
    sse_max_stream_s: float = Field(default=600.0, gt=0, le=86_400)
    """An event stream's lifetime: then the server ends it with a ``retry:`` hint and the
    client reconnects (and is counted against the caps again)."""
    worker_concurrency: int = Field(default=2, ge=1, le=64)
    job_lease_s: float = Field(default=120.0, gt=0)
    sweep_interval_s: float = Field(default=30.0, gt=0)
    max_job_crashes: int = Field(default=3, ge=1, le=100)
    """Times the slow system's handling of one job may crash (raise, or its worker die) before
    the job ends failed with ``internal_error`` and is never dispatched again."""
    webhook_secret: str | None = None
    webhook_allow_private: bool = False
    """Deliver webhooks to any unicast address, loopback, private and link-local included (a
    service whose every tenant is trusted, or tests); multicast and unspecified stay refused."""
    webhook_allow: Annotated[tuple[str, ...], NoDecode] = ()
    """Comma-separated networks (CIDR or one address) and host names that webhooks may reach
    although they are not public, e.g. ``10.1.0.0/16,hooks.internal``."""
    webhook_timeout_s: float = Field(default=10.0, gt=0, le=120)
    """One webhook try's whole time: resolving, connecting, sending, the status and the first
    few KB of the answer. A receiver slower than this is a failed try."""
    log_level: str = "INFO"
    auth: AuthMode = AuthMode.AUTO
    """How callers are authenticated (``AuthMode``); ``none`` refuses a non-loopback bind."""
    metrics_public: bool = False
    """Serve ``/metrics`` without a key (a scraper on a trusted network); else it needs one."""
    allowed_hosts: Annotated[tuple[str, ...], NoDecode] = ()
    """Comma-separated host names a ``Host`` header may name under ``DUPLEX_AUTH=none``, besides
    ``localhost`` and loopback addresses (a page whose name rebinds to 127.0.0.1 is refused)."""
    keep_alive_timeout_s: int = Field(default=5, ge=1, le=600)
    """How long an idle keep-alive connection stays open between requests."""
    limit_concurrency: int = Field(default=500, ge=1, le=100_000)
    """Open connections plus running requests one API process serves; a request past it gets
    503 at once (below the descriptor limit, so the process keeps room for its own files)."""
    request_head_timeout_s: float = Field(default=10.0, gt=0, le=600)
    """The most a client may take to send a request's line and headers (from its connection or
    its first byte): then the connection gets 408 and is closed."""
    request_body_timeout_s: float = Field(default=30.0, gt=0, le=3600)
    """The most a client may take to send a request's body once its headers arrived: then 408
    and the connection is closed."""

    @field_validator("cache_dir", mode="before")
    @classmethod
    def _empty_means_off(cls, value: object) -> object:
        return None if value == "" else value

    @field_validator("webhook_allow", mode="before")
    @classmethod
    def _comma_separated(cls, value: object) -> object:
        if not isinstance(value, str):
            return value
        entries = tuple(entry.strip() for entry in value.split(",") if entry.strip())
        AddressPolicy.parse(allow_private=False, allow=entries)  # a bad entry fails at start-up
        return entries

    @field_validator("allowed_hosts", mode="before")
    @classmethod
    def _host_names(cls, value: object) -> object:
        if isinstance(value, str):
            value = value.split(",")
        if not isinstance(value, (list, tuple)):
            return value
        entries = tuple(str(entry).strip().lower() for entry in value if str(entry).strip())
        for entry in entries:
            # A name as a Host header carries it, without port: a typo fails at start-up.
            if not entry.isascii() or any(c in entry for c in ":/[]@ \t"):
                raise ValueError(f"DUPLEX_ALLOWED_HOSTS: '{entry}' is not a host name (no "
                                 "scheme, port or path)")
        return entries

    def webhook_policy(self) -> AddressPolicy:
        """Which addresses webhooks may be delivered to (``app.webhooks.address``)."""
        return AddressPolicy.parse(allow_private=self.webhook_allow_private,
                                   allow=self.webhook_allow)

    def _llm(self, base_url: str | None, model: str, api_key: str | None, *,
             budget_s: float | None = None, retry_timeouts: bool = True) -> LLMConfig | None:
        if not base_url:
            return None
        return LLMConfig(base_url=base_url, model=model, api_key=api_key,
                         timeout_s=self.llm_timeout_s, max_retries=self.llm_max_retries,
                         max_tokens=self.llm_max_tokens, budget_s=budget_s,
                         retry_timeouts=retry_timeouts)

    def fast_llm(self) -> LLMConfig | None:
        """The fast model's client config, or None when the offline extractor is used. Its calls
        run inside an HTTP request: bounded by the fast budget, a timeout not retried."""
        return self._llm(self.fast_llm_base_url, self.fast_llm_model, self.fast_llm_api_key,
                         budget_s=self.fast_budget_s, retry_timeouts=False)

    def slow_llm(self) -> LLMConfig | None:
        """The slow model's client config, or None when only deterministic repairs run."""
        return self._llm(self.slow_llm_base_url, self.slow_llm_model, self.slow_llm_api_key)

    def fast_planner_limit_s(self, requested: float | None = None) -> float:
        """The planner limit of a request that asked for ``requested`` (None: the default),
        capped: the one rule for every planner run inside a request."""
        return min(requested or self.fast_planner_time_limit_s,
                   self.max_request_planner_time_limit_s)

    def planner_limits(self, time_limit_s: float) -> SolverLimits:
        """The limits of a planner run of ``time_limit_s`` under this memory limit."""
        return SolverLimits(time_limit_s=time_limit_s, memory_limit_mb=self.planner_memory_limit_mb)

    def fast_limits(self, requested: float | None = None) -> SolverLimits:
        """The limits of a planner run inside a request (``fast_planner_limit_s``)."""
        return self.planner_limits(self.fast_planner_limit_s(requested))

    def slow_limits(self) -> SolverLimits:
        """The limits of a planner run of the slow system (the paper's budget)."""
        return self.planner_limits(self.slow_planner_time_limit_s)

    def fast_lease_s(self, planner_limit_s: float) -> float:
        """The lease the fast path holds its job under: longer than the fast path can take (its
        LLM budget, then its planner limit), so the sweeper never hands the slow system a job the
        fast path still works; short enough that a process that died frees it soon."""
        return self.fast_budget_s + planner_limit_s + FAST_LEASE_MARGIN_S

