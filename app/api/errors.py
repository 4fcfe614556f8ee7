"""The one place where errors become HTTP: RFC 9457 problem details with a stable ``code``."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from http import HTTPStatus
from typing import Any
from urllib.parse import unquote

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DataError
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.api.schemas import Problem
from app.api.text_checks import INVALID_TEXT, printable
from app.pipeline.errors import (
    BusyError,
    IdempotencyKeyReusedError,
    InvalidReportError,
    PipelineError,
    RefusedError,
    StatusConflictError,
    TooLargeError,
)
from app.planning import PlanningError
from app.planning.model import GoalNotConjunctiveError, UnsupportedRequirementError

log = logging.getLogger("duplex.api")

PROBLEM_JSON = "application/problem+json"
# PostgreSQL's words for a NUL character in a text or JSON value it was given.
_NUL_MARKERS = ('invalid byte sequence for encoding "UTF8": 0x00', "\\u0000 cannot be converted")
TYPE_BASE = "https://duplex.dev/problems/"

# Planning-core errors are the client's input being wrong; each code keeps its own status.
_PLANNING_STATUS = {
    "unknown_domain": 404,
    "planner_unavailable": 503,
}


class APIError(Exception):
    """An error raised by the service layer with its HTTP mapping."""

    status = 400
    code = "bad_request"
    title = "Bad request"

    def __init__(self, detail: str, *, headers: dict[str, str] | None = None,
                 extra: dict[str, Any] | None = None) -> None:
        super().__init__(detail)
        self.detail = detail
        self.headers = headers or {}
        self.extra = extra or {}


class NotFound(APIError):
    status, code, title = 404, "not_found", "Not found"


class Unauthorized(APIError):
    status, code, title = 401, "unauthorized", "Unauthorized"


class Forbidden(APIError):
    status, code, title = 403, "forbidden", "Forbidden"


class Conflict(APIError):
    status, code, title = 409, "conflict", "Conflict"


class PreconditionFailed(APIError):
    """An ``If-Match`` that names another version than the resource's current one."""

    status, code, title = 412, "precondition_failed", "Precondition failed"


class NotAcceptable(APIError):
    status, code, title = 406, "not_acceptable", "Not acceptable"


class PayloadTooLarge(APIError):
    status, code, title = 413, "payload_too_large", "Payload too large"


class RateLimited(APIError):
    status, code, title = 429, "rate_limited", "Too many requests"


class TooManyStreams(APIError):
    """An event stream past a cap on open streams (the key's or the server's)."""

    status, code, title = 429, "too_many_streams", "Too many event streams"


class PlannerBusy(APIError):
    """Every planner slot stayed busy for the request's planner budget: nothing was planned or
    stored, and the client may send the request again after ``Retry-After``."""

    status, code, title = 503, "planner_busy", "Planner busy"


class InvalidProgress(APIError):
    """A progress report that does not fit the job's plan or domain."""

    status, code, title = 422, "invalid_progress", "Invalid progress report"


class IdempotencyKeyReused(APIError):
    status, code, title = 422, "idempotency_key_reused", "Idempotency key reused"


# Each refusal's own code: a 422 that names what did not fit.
_REFUSED: dict[str, type[APIError]] = {
    IdempotencyKeyReusedError.code: IdempotencyKeyReused,
    InvalidReportError.code: InvalidProgress,
}


def pipeline_problem(exc: PipelineError) -> APIError:
    """The problem a use case's refusal answers with: one mapping per kind of the pipeline's."""
    match exc:
        case BusyError():
            return PlannerBusy(f"every planner slot stayed busy for the request's planner budget "
                               f"of {exc.waited_s:g} s; send it again later",
                               headers={"Retry-After": str(exc.retry_after_s)})
        case StatusConflictError():
            return Conflict(str(exc), extra={"job_status": str(exc.status)})
        case TooLargeError():
            return PayloadTooLarge(str(exc))
        case RefusedError():
            return _REFUSED.get(exc.code, APIError)(str(exc))
        case _:
            # GoneError (a row gone mid-request) was answered as a plain bad request; kept so.
            return APIError(str(exc))


def _planning_extra(exc: PlanningError) -> dict[str, Any]:
    """The members a typed refusal adds for a client to act on without reading the detail."""
    cause = exc.__cause__
    if isinstance(exc, UnsupportedRequirementError):
        return {"requirements": list(exc.requirements)}
    if isinstance(exc, GoalNotConjunctiveError):
        return {"connectives": list(exc.connectives)}
    if isinstance(cause, GoalNotConjunctiveError):  # wrapped by the drafting of an example
        return {"connectives": list(cause.connectives)}
    return {}


def _validation_item(error: Mapping[str, Any]) -> dict[str, Any]:
    """One pydantic error as the problem body lists it; the client's keys and words, which may
    be text no encoder can write, are escaped."""
    loc = list(error.get("loc", ()))
    if error.get("type") == INVALID_TEXT:
        # That check runs on the whole body; its context says where inside.
        loc += list((error.get("ctx") or {}).get("path", ()))
    return {"loc": [printable(str(x)) for x in loc], "msg": printable(str(error.get("msg", ""))),
            "type": str(error.get("type", ""))}


def problem(status: int, code: str, title: str, detail: str, *, instance: str | None = None,
            headers: dict[str, str] | None = None, **extra: Any) -> JSONResponse:
    body: dict[str, Any] = {"type": TYPE_BASE + code, "title": title, "status": status,
                            "detail": printable(detail), "code": code}
    if instance:
        body["instance"] = instance
    body.update(extra)
    return JSONResponse(body, status_code=status, media_type=PROBLEM_JSON, headers=headers)


def install(app: FastAPI) -> None:
    """Register the handlers that turn every error into a problem-details body."""

    @app.exception_handler(APIError)
    async def _api(request: Request, exc: APIError) -> JSONResponse:
        return problem(exc.status, exc.code, exc.title, exc.detail, instance=request.url.path,
                       headers=exc.headers, **exc.extra)

    @app.exception_handler(PipelineError)
    async def _pipeline(request: Request, exc: PipelineError) -> JSONResponse:
        return await _api(request, pipeline_problem(exc))

    @app.exception_handler(PlanningError)
    async def _planning(request: Request, exc: PlanningError) -> JSONResponse:
        status = _PLANNING_STATUS.get(exc.code, 422)
        return problem(status, exc.code, "Invalid planning input", str(exc),
                       instance=request.url.path, **_planning_extra(exc))

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = [_validation_item(e) for e in exc.errors()]
        # Text that is not valid UTF-8 stops the body's validation: the detail says where.
        detail = next((e["msg"] for e in errors if e["type"] == INVALID_TEXT),
                      "the request body or parameters do not match the API schema")
        return problem(422, "validation_error", "Invalid request", detail,
                       instance=request.url.path, errors=errors[:50])

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        code = {400: "invalid_body", 404: "not_found", 405: "method_not_allowed",
                413: "payload_too_large"}.get(exc.status_code, "http_error")
        try:
            title = HTTPStatus(exc.status_code).phrase
        except ValueError:
            title = "HTTP error"
        detail = str(exc.detail)
        if detail == title and exc.status_code in (404, 405):
            # Starlette's detail repeats the title; say what was asked for instead.
            detail = f"no route for {request.method} {request.url.path}"
        elif exc.status_code == 400 and detail == "There was an error parsing the body":
            # FastAPI's words for a body it could not read at all; its cause says why.
            detail = ("the JSON body is nested too deeply to parse"
                      if isinstance(exc.__cause__, RecursionError)
                      else "the request body could not be decoded: send UTF-8 JSON")
        return problem(exc.status_code, code, title, detail,
                       instance=request.url.path, headers=getattr(exc, "headers", None))

    @app.exception_handler(DataError)
    async def _data(request: Request, exc: DataError) -> JSONResponse:
        # A NUL in a path or query parameter reaches PostgreSQL as it is (bodies are checked by
        # the schemas): the client's input, not a server fault. Any other data error is one
        # (a NUL the model wrote, say), re-raised so the server-error path answers 500 and
        # logs it.
        sent = unquote(request.url.path) + unquote(request.url.query)
        if "\x00" in sent and any(marker in str(exc) for marker in _NUL_MARKERS):
            return problem(422, "invalid_character", "Invalid character",
                           "the request contains a NUL character (U+0000), which cannot be "
                           "stored or looked up", instance=request.url.path)
        raise exc

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        log.error("unhandled error", exc_info=exc,
                  extra={"method": request.method, "path": request.url.path})
        return problem(500, "internal_error", "Internal error",
                       "an unexpected error occurred; it has been logged",
                       instance=request.url.path)


PROBLEMS: dict[int | str, dict[str, Any]] = {
    "4XX": {"model": Problem, "description": f"the request was refused ({PROBLEM_JSON})"},
    "5XX": {"model": Problem, "description": f"the server could not answer ({PROBLEM_JSON})"},
}
"""The error responses of every route, for the OpenAPI document: problem details."""
