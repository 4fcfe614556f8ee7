"""Per-request phase timing of ``POST /v1/plans`` inside the server (``perf/load.py --trace``).

Python imports this module at start-up when its folder is on ``PYTHONPATH``; it does nothing
unless ``DUPLEX_PHASE_TRACE`` names a file. Once the plans route is imported, it wraps the
pipeline's steps (``STEPS``) so that each marks its entry and exit on the request's own list
(a context variable, which ``asyncio.to_thread`` and new tasks inherit), and writes one JSON
line per request: the marks in milliseconds from the request's arrival, and the planner time
the solve reports. ``perf/phases.py`` turns the lines into the table of where the time goes.
A step that is no longer where ``STEPS`` says is listed in the file's first line, not skipped
silently: the table then says which.
"""

from __future__ import annotations

import contextvars
import functools
import importlib
import importlib.abc
import inspect
import json
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

STEPS: tuple[tuple[str, str], ...] = (
    ("app.pipeline.submit", "run_fast"),
    ("app.pipeline.submit", "_create_job"),
    ("app.pipeline.submit", "_follow_up"),
    ("app.pipeline.submit", "settle_fast"),
    ("app.pipeline.store", "_settle_step_by_step"),
    ("app.pipeline.fast", "extract"),
    ("app.pipeline.fast", "run_planner_step"),
    ("app.pipeline.fast", "evaluate_extraction"),
    ("app.llm.client", "LLMClient._post_once"),
    ("app.pipeline.evaluate", "check_extraction"),
    ("app.pipeline.evaluate", "ground_extraction"),
    ("app.pipeline.evaluate", "to_problem_pddl"),
    ("app.pipeline.evaluate", "solve_with"),
    ("app.planning.downward.solve", "run_planner_component"),
    ("app.planning.downward.solve", "_solved"),
    ("app.pipeline.evaluate", "validate_texts"),
    ("app.pipeline.evaluate", "say_plan"),
)
TRACED_PATH = "/v1/plans"
_TRIGGER = "app.api.routes.plans"

Marks = list[tuple[str, float]]


class _Tracer:
    def __init__(self, out: str) -> None:
        self.out = out
        self.marks: contextvars.ContextVar[Marks | None] = contextvars.ContextVar(
            "phase_marks", default=None)
        self.lock = threading.Lock()

    def mark(self, name: str) -> None:
        marks = self.marks.get()
        if marks is not None:
            marks.append((name, time.perf_counter()))

    def write(self, line: dict[str, Any]) -> None:
        with self.lock, open(self.out, "a", encoding="utf-8") as out:
            out.write(json.dumps(line) + "\n")

    def wrap(self, fn: Callable[..., Any], label: str) -> Callable[..., Any]:
        mark = self.mark
        planner = label == "solve_with"

        def note(value: Any) -> None:
            if planner:  # the solve result's own planner time: what the overhead leaves out
                mark(f"planner_s={getattr(value, 'planner_time_s', 0.0)}")

        if inspect.iscoroutinefunction(fn):
            @functools.wraps(fn)
            async def wrapped_async(*args: Any, **kwargs: Any) -> Any:
                mark(label + ">")
                try:
                    value = await fn(*args, **kwargs)
                    note(value)
                    return value
                finally:
                    mark(label + "<")
            return wrapped_async

        @functools.wraps(fn)
        def wrapped(*args: Any, **kwargs: Any) -> Any:
            mark(label + ">")
            try:
                value = fn(*args, **kwargs)
                note(value)
                return value
            finally:
                mark(label + "<")
        return wrapped

    def install(self, steps: Sequence[tuple[str, str]]) -> None:
        missing: list[str] = []
        for module_name, attribute in steps:
            try:
                holder: Any = importlib.import_module(module_name)
                *outer, name = attribute.split(".")
                for part in outer:
                    holder = getattr(holder, part)
                setattr(holder, name, self.wrap(getattr(holder, name), name))
            except (ImportError, AttributeError):
                missing.append(f"{module_name}:{attribute}")
        self.write({"missing": missing})
        self._wrap_middleware()

    def _wrap_middleware(self) -> None:
        from app.api import middleware

        inner = middleware.RequestContextMiddleware.__call__
        tracer = self

        async def traced(self: Any, scope: Any, receive: Any, send: Any) -> None:
            if scope.get("type") != "http" or scope.get("path") != TRACED_PATH:
                await inner(self, scope, receive, send)
                return
            started = time.perf_counter()
            marks: Marks = [("request>", started)]
            tracer.marks.set(marks)

            async def sending(message: Any) -> None:
                if message["type"] == "http.response.start":
                    marks.append(("response>", time.perf_counter()))
                await send(message)

            try:
                await inner(self, scope, receive, sending)
            finally:
                marks.append(("request<", time.perf_counter()))
                planner = [float(n.split("=", 1)[1]) for n, _ in marks if n.startswith("planner_s=")]
                tracer.write({
                    "marks": [[n, round((t - started) * 1000, 4)] for n, t in marks
                              if not n.startswith("planner_s=")],
                    "planner_ms": round(sum(planner) * 1000, 4) if planner else None,
                })

        middleware.RequestContextMiddleware.__call__ = traced  # type: ignore[method-assign]


class _InstallOnImport(importlib.abc.MetaPathFinder):
    """Install the wrappers when the plans route is first imported: the app is built then, and
    the steps' modules are imported by it."""

    def __init__(self, tracer: _Tracer) -> None:
        self.tracer = tracer

    def find_spec(self, fullname: str, path: Any, target: Any = None) -> None:
        if fullname == _TRIGGER:
            sys.meta_path.remove(self)
            self.tracer.install(STEPS)
        return None


_out = os.environ.get("DUPLEX_PHASE_TRACE")
if _out:
    sys.meta_path.insert(0, _InstallOnImport(_Tracer(_out)))
