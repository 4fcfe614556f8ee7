"""When to wait before retrying a transient fault, and for how long."""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from datetime import UTC, datetime
from email.utils import parsedate_to_datetime

# Exponential backoff: 0.5 s, 1 s, 2 s, ... capped at 8 s, so three retries stay well inside the
# slow system's 60 s call budget while still spacing out a server that is briefly overloaded.
BACKOFF_BASE_S = 0.5
BACKOFF_MAX_S = 8.0

# A server asking for more than this is not coming back soon; waiting longer inside one call would
# hold a worker (or the fast path's HTTP request) hostage, so wait this much and let the caller's
# own retry-later logic take over if it fails again.
RETRY_AFTER_CAP_S = 30.0

# A call with a budget starts another try (a retry or a format fallback) only with at least this
# much of it left: a model rarely answers in less, and a try cut shorter only adds a request.
MIN_TRY_S = 1.0


def is_transient_status(status_code: int) -> bool:
    """Return whether an HTTP status is a fault worth retrying (429 and 5xx; no other 4xx)."""
    return status_code == 429 or status_code >= 500


def backoff_delay(retry: int, rng: random.Random) -> float:
    """Return the wait before retry number ``retry`` (0-based): exponential, with equal jitter.

    Half the step is fixed and half random, so clients that failed together spread out but each
    still waits at least half the step.
    """
    step = min(BACKOFF_MAX_S, BACKOFF_BASE_S * 2.0**retry)
    return step / 2.0 + rng.uniform(0.0, step / 2.0)


def retry_after_delay(headers: Mapping[str, str], now: datetime | None = None) -> float | None:
    """Return the wait a response asks for (``retry-after-ms``, ``Retry-After`` seconds or HTTP
    date), capped at ``RETRY_AFTER_CAP_S``; None when it asks for nothing readable."""
    delay = _retry_after_ms(headers.get("retry-after-ms"))
    if delay is None:
        delay = _retry_after(headers.get("retry-after"), now or datetime.now(UTC))
    if delay is None or math.isnan(delay):
        return None
    return min(max(delay, 0.0), RETRY_AFTER_CAP_S)


def _retry_after_ms(value: str | None) -> float | None:
    # OpenAI sends this finer-grained header next to Retry-After.
    if value is None:
        return None
    try:
        return float(value.strip()) / 1000.0
    except ValueError:
        return None


def _retry_after(value: str | None, now: datetime) -> float | None:
    if value is None or not value.strip():
        return None
    text = value.strip()
    try:
        return float(text)
    except ValueError:
        pass
    try:
        when = parsedate_to_datetime(text)
    except (TypeError, ValueError):
        return None
    if when.tzinfo is None:  # RFC 9110 dates are GMT; a naive result means it said so implicitly
        when = when.replace(tzinfo=UTC)
    return (when - now).total_seconds()
