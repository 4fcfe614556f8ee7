"""What only the API serves with, next to the process's ``Resources``: the API-key cache, the
rate limiter and the open job event streams. Built in the app's lifespan, on ``app.state.api``.
"""

from __future__ import annotations

from dataclasses import dataclass

from fastapi import Request

from app.api.auth import KeyCache, RateLimiter
from app.api.event_streams import EventHub, StreamLimits
from app.resources import Resources


@dataclass(frozen=True)
class ApiState:
    limiter: RateLimiter
    keys: KeyCache
    streams: EventHub
    """Open job event streams: their caps and one shared poll per watched job."""

    @classmethod
    def open(cls, resources: Resources) -> ApiState:
        settings = resources.settings
        return cls(
            limiter=RateLimiter(settings.rate_limit_per_minute), keys=KeyCache(),
            streams=EventHub(resources.sessions, resources.metrics, StreamLimits(
                per_key=settings.sse_max_streams_per_key, overall=settings.sse_max_streams,
                lifetime_s=settings.sse_max_stream_s)),
        )


def api_state(request: Request) -> ApiState:
    state: ApiState = request.app.state.api
    return state
