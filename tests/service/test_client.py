"""app/client.py against a real ``duplex serve`` (SQLite, in-process worker, real Fast Downward).

The fast and the slow LLM are scripted fakes over HTTP, told apart by a marker in the task text.
Every scenario runs with the sync client and with the async one: ``Duplex`` below calls either
through one awaitable interface (the sync client in a worker thread, as a program would call it
from its own thread), so both are held to the same assertions. Requests are recorded by a
transport wrapper, the client's own documented injection point, so the conditional polling can
be checked on the wire.
"""

from __future__ import annotations

import asyncio
import subprocess
import sys
import uuid
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import ROOT, Server, start_server
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    blocksworld_only,
    repair_answer,
    task_text,
)

from app.client import PLAN_FORMATS, AsyncDuplexClient, DuplexClient, DuplexError
from app.planning.export import PlanFormat

SLOW_DELAY_S = 1.6
"""How long the slow model thinks: a few of the client's 0.5 s polls fall inside it."""

PROBLEM = """(define (problem two) (:domain blocksworld)
  (:objects b1 b2)
  (:init (on b1 b2) (on-table b2) (clear b1) (arm-empty))
  (:goal (on b2 b1)))"""


@dataclass(frozen=True)
class Exchange:
    method: str
    path: str
    if_none_match: str | None
    status: int
    etag: str | None


@dataclass
class Wire:
    """What went over the wire, in order."""

    exchanges: list[Exchange] = field(default_factory=list)

    def record(self, request: httpx.Request, response: httpx.Response) -> None:
        self.exchanges.append(Exchange(request.method, request.url.path,
                                       request.headers.get("If-None-Match"),
                                       response.status_code, response.headers.get("ETag")))

    def job_polls(self, job_id: str) -> list[Exchange]:
        return [e for e in self.exchanges if e.method == "GET" and e.path == f"/v1/jobs/{job_id}"]


class _SyncRecorder(httpx.BaseTransport):
    def __init__(self, wire: Wire) -> None:
        self._inner, self._wire = httpx.HTTPTransport(), wire

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        response = self._inner.handle_request(request)
        self._wire.record(request, response)
        return response

    def close(self) -> None:
        self._inner.close()


class _AsyncRecorder(httpx.AsyncBaseTransport):
    def __init__(self, wire: Wire) -> None:
        self._inner, self._wire = httpx.AsyncHTTPTransport(), wire

    async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
        response = await self._inner.handle_async_request(request)
        self._wire.record(request, response)
        return response

    async def aclose(self) -> None:
        await self._inner.aclose()


class Duplex:
    """The sync or the async client behind one awaitable call."""

    def __init__(self, client: DuplexClient | AsyncDuplexClient, wire: Wire) -> None:
        self.client, self.wire = client, wire

    async def call(self, method: str, *args: Any, **kwargs: Any) -> Any:
        bound = getattr(self.client, method)
        if isinstance(self.client, AsyncDuplexClient):
            return await bound(*args, **kwargs)
        return await asyncio.to_thread(bound, *args, **kwargs)


@dataclass(frozen=True)
class Service:
    server: Server
    fast: FakeLLM
    slow: FakeLLM


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    tmp: Path = tmp_path_factory.mktemp("client")
    # Blocksworld alone: the server starts faster, and the other built-in domains' state
    # (checked at start-up) is not what these tests are about.
    domains = blocksworld_only(tmp)
    with FakeLLM() as fast, FakeLLM() as slow:
        # Without (arm-empty) no action can fire: the fast path fails, the slow system repairs.
        fast.set_default(Reply.json(MISSING_ARM_EMPTY))
        slow.set_default(Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=SLOW_DELAY_S))
        server = start_server(tmp, database_url=f"sqlite+aiosqlite:///{tmp / 'duplex.db'}", env={
            "DUPLEX_FAST_LLM_BASE_URL": fast.url, "DUPLEX_FAST_LLM_MODEL": "small",
            "DUPLEX_SLOW_LLM_BASE_URL": slow.url, "DUPLEX_SLOW_LLM_MODEL": "large",
            "DUPLEX_MAX_REPAIR_ROUNDS": "1", "DUPLEX_DOMAINS_DIR": str(domains),
        })
        try:
            yield Service(server, fast, slow)
        finally:
            server.stop()


@pytest.fixture(params=["sync", "async"])
async def duplex(request: pytest.FixtureRequest, service: Service) -> AsyncIterator[Duplex]:
    wire = Wire()
    if request.param == "sync":
        with DuplexClient(service.server.url, transport=_SyncRecorder(wire)) as sync_client:
            yield Duplex(sync_client, wire)
    else:
        async with AsyncDuplexClient(service.server.url,
                                     transport=_AsyncRecorder(wire)) as async_client:
            yield Duplex(async_client, wire)


def _marker() -> str:
    return f"T{uuid.uuid4().hex[:10]}"


async def test_plan_answered_by_the_fast_system(duplex: Duplex, service: Service) -> None:
    marker = _marker()
    service.fast.when(marker, Reply.json(GOOD_EXTRACTION))
    job = await duplex.call("plan", "blocksworld", task_text(marker))
    assert (job["status"], job["system"]) == ("succeeded", "fast"), job
    assert job["plan"][-1] == "(stack b2 b1)"
    assert len(job["plan_words"]) == len(job["plan"])
    # One POST, no polling: a final answer needs none.
    assert [(e.method, e.path, e.status) for e in duplex.wire.exchanges] == [
        ("POST", "/v1/plans", 200)]
    # The plan holds on the problem the fast system built, by the service's validator.
    history = await duplex.call("attempts", job["id"])
    verdict = await duplex.call("validate", history[0]["revision"]["pddl"], job["plan"],
                                domain="blocksworld")
    assert verdict["valid"] is True, verdict


async def test_plan_with_wait_follows_the_slow_system(duplex: Duplex, service: Service) -> None:
    job = await duplex.call("plan", "blocksworld", task_text(_marker()), wait=30)
    assert (job["status"], job["system"]) == ("succeeded", "slow"), job
    assert job["plan"][-1] == "(stack b2 b1)"

    polls = duplex.wire.job_polls(job["id"])
    assert polls[0].if_none_match is None and polls[0].status == 200
    # Every later poll is conditional on the last ETag the client saw; while the slow model
    # thought, the job did not change and the server answered 304 with no body.
    seen = polls[0].etag
    for poll in polls[1:]:
        assert poll.if_none_match == seen, polls
        if poll.status == 200:
            seen = poll.etag
        else:
            assert poll.status == 304 and poll.etag == seen, polls
    assert sum(p.status == 304 for p in polls) >= 1, polls
    assert polls[-1].status == 200  # the final state came back with a body

    # get_job is one plain read of the same state.
    assert await duplex.call("get_job", job["id"]) == job
    history = await duplex.call("attempts", job["id"])
    assert [(a["system"], a["outcome"]) for a in history] == [("fast", "failed"),
                                                              ("slow", "succeeded")]
    assert history[0]["failure_reason"] == "unsolvable"
    assert history[1]["llm_calls"][0]["model"] == "large"
    assert "(arm-empty)" in history[1]["revision"]["pddl"]


async def test_plan_export_in_each_format(duplex: Duplex) -> None:
    # A plan the slow system found: exported from the problem of the attempt that found it.
    job = await duplex.call("plan", "blocksworld", task_text(_marker()))
    assert job["status"] in ("queued", "running"), job
    with pytest.raises(DuplexError) as early:
        await duplex.call("plan_export", job["id"], format="pddl")
    assert (early.value.status, early.value.code) == (409, "conflict"), early.value.problem
    job = await duplex.call("wait", job["id"], timeout=30)
    assert (job["status"], job["system"]) == ("succeeded", "slow"), job
    structured = await duplex.call("plan_export", job["id"])
    assert [s["pddl"] for s in structured["steps"]] == job["plan"]
    assert [s["text"] for s in structured["steps"]] == job["plan_words"]
    pddl = await duplex.call("plan_export", job["id"], format="pddl")
    assert pddl.splitlines() == [*job["plan"], f"; cost = {len(job['plan'])} (unit cost)"]
    tree = await duplex.call("plan_export", job["id"], format="BT", checks=True)
    assert tree.startswith("<?xml") and '<Condition ID="Holds_arm-empty"' in tree
    assert tree.count("<Action ID=") >= len(job["plan"])
    with pytest.raises(ValueError, match="known: json, pddl, bt"):
        await duplex.call("plan_export", job["id"], format="yaml")


async def test_plan_without_wait_returns_the_queued_job(duplex: Duplex) -> None:
    job = await duplex.call("plan", "blocksworld", task_text(_marker()),
                            idempotency_key=f"k-{uuid.uuid4().hex}")
    assert job["status"] in ("queued", "running"), job
    final = await duplex.call("wait", job["id"], timeout=30)
    assert final["status"] == "succeeded", final


async def test_idempotency_key_replays_the_same_job(duplex: Duplex, service: Service) -> None:
    marker, key = _marker(), f"k-{uuid.uuid4().hex}"
    service.fast.when(marker, Reply.json(GOOD_EXTRACTION))
    first = await duplex.call("plan", "blocksworld", task_text(marker), idempotency_key=key)
    again = await duplex.call("plan", "blocksworld", task_text(marker), idempotency_key=key)
    assert again["id"] == first["id"] and again.get("idempotent_replay") is True


async def test_cancel_stops_a_running_job(duplex: Duplex) -> None:
    job = await duplex.call("plan", "blocksworld", task_text(_marker()))
    assert job["status"] in ("queued", "running"), job
    asked = await duplex.call("cancel", job["id"])
    assert asked["id"] == job["id"] and asked["cancel_requested"] is True
    final = await duplex.call("wait", job["id"], timeout=30)
    assert (final["status"], final["failure_reason"]) == ("cancelled", "cancelled"), final
    # Cancelling a final job changes nothing.
    assert (await duplex.call("cancel", job["id"]))["status"] == "cancelled"


async def test_solve_and_validate(duplex: Duplex) -> None:
    solved = await duplex.call("solve", PROBLEM, domain="blocksworld", time_limit=10)
    assert solved["status"] == "solved", solved
    assert solved["plan"] == ["(unstack b1 b2)", "(putdown b1)", "(pickup b2)", "(stack b2 b1)"]
    good = await duplex.call("validate", PROBLEM, solved["plan"], domain="blocksworld")
    assert good["valid"] is True, good
    # The same plan less its last step leaves the goal unmet.
    short = await duplex.call("validate", PROBLEM, solved["plan"][:-1], domain="blocksworld")
    assert short["valid"] is False and short["unmet_goals"] == ["(on b2 b1)"], short
    # A step out of order fails at that step, on its unmet precondition.
    wrong = await duplex.call("validate", PROBLEM, ["(pickup b2)"], domain="blocksworld")
    assert (wrong["valid"], wrong["failed_step"]) == (False, 1), wrong
    # The domain can be sent as text instead of an id.
    text = (await duplex.call("domain", "blocksworld"))["pddl"]
    by_text = await duplex.call("solve", PROBLEM, domain_pddl=text)
    assert by_text["status"] == "solved" and len(by_text["plan"]) == 4


async def test_domains(duplex: Duplex) -> None:
    listed = await duplex.call("domains")
    assert "blocksworld" in {d["id"] for d in listed}
    one = await duplex.call("domain", "blocksworld")
    assert one["id"] == "blocksworld"
    assert set(one["predicates"]) == {"on", "on-table", "clear", "holding", "arm-empty"}
    assert "extraction_schema" in one


@pytest.mark.parametrize(("method", "args", "kwargs", "status", "code"), [
    ("get_job", ("j-does-not-exist",), {}, 404, "not_found"),
    ("attempts", ("j-does-not-exist",), {}, 404, "not_found"),
    ("cancel", ("j-does-not-exist",), {}, 404, "not_found"),
    ("domain", ("no-such-domain",), {}, 404, "not_found"),
    ("plan", ("no-such-domain", "Put b2 on b1."), {}, 404, "unknown_domain"),
    ("solve", (PROBLEM,), {}, 400, "bad_request"),  # neither a domain id nor its text
    ("plan", ("blocksworld", ""), {}, 422, "validation_error"),
])
async def test_errors_carry_the_problem_code(duplex: Duplex, method: str, args: tuple[Any, ...],
                                             kwargs: dict[str, Any], status: int,
                                             code: str) -> None:
    with pytest.raises(DuplexError) as caught:
        await duplex.call(method, *args, **kwargs)
    error = caught.value
    assert (error.status, error.code) == (status, code), error.problem
    assert error.problem["status"] == status and error.problem["detail"]
    assert code in str(error)


def test_the_clients_plan_formats_are_the_servers() -> None:
    assert tuple(f.value for f in PlanFormat) == PLAN_FORMATS


def test_the_client_imports_no_planning_core() -> None:
    # A robot's backend installs the SDK for HTTP calls; the core is the server's.
    loaded = subprocess.run(
        [sys.executable, "-c", "import sys, app.client; app.client._plan_params('BT', True); "
         "print(sorted(m for m in sys.modules if m.startswith('app.planning')))"],
        capture_output=True, text=True, check=True, cwd=ROOT).stdout.strip()
    assert loaded == "[]"
