"""The pipeline's errors: one base, one kind per way a use case refuses a request.

``app.api.errors`` maps each kind to its problem details, once; the pipeline knows no HTTP. A
kind is raised as it is, or as a subclass where one use case has a refusal of its own code.
"""

from __future__ import annotations

import math

from app.db.enums import JobStatus


class PipelineError(Exception):
    """A use case refused its request; nothing was stored for it."""


class RefusedError(PipelineError):
    """The request does not fit what it names (its job's plan, an earlier request's body)."""

    code = "refused"
    """Which refusal: each kind below names its own, stable across releases."""


class IdempotencyKeyReusedError(RefusedError):
    """The key names an earlier request with another body (the Idempotency-Key draft's 422):
    answering with that request's job would hand the client a plan for a task it did not send."""

    code = "idempotency_key_reused"


class InvalidReportError(RefusedError):
    """A progress report that does not fit the job's plan or domain (step out of range, unknown
    facts)."""

    code = "invalid_progress"


class StatusConflictError(PipelineError):
    """What was asked needs the job in another status (a plan needs a succeeded job), or the job
    changed while the request was taken."""

    def __init__(self, message: str, status: JobStatus) -> None:
        super().__init__(message)
        self.status = status


class BusyError(PipelineError):
    """What the request needs stayed busy for as long as it may wait (``app.pipeline.slots``'s
    ``NoPlannerSlotError``); it may be sent again later."""

    def __init__(self, message: str, waited_s: float) -> None:
        super().__init__(message)
        self.waited_s = waited_s

    @property
    def retry_after_s(self) -> int:
        """When to send it again: a slot held by a request like this one is free within it."""
        return max(1, math.ceil(self.waited_s))


class TooLargeError(PipelineError):
    """The task and observation are longer than the server reads."""


class GoneError(PipelineError):
    """The job's row was gone when the request read it back."""
