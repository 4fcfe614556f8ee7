"""Event streams (``GET /v1/jobs/{id}/events``) are bounded: caps per key and per process (429
with Retry-After past them), one database poll per watched job whatever the number of its
streams, and a lifetime after which the server ends a stream with a ``retry:`` hint.

Over real HTTP against real ``duplex serve`` processes with real keys. A scripted slow model
that takes minutes to answer keeps one job ``running`` (the one worker slot busy), so later
jobs stay ``queued``: both are jobs whose streams stay open.
"""

from __future__ import annotations

import json
import re
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import ExitStack
from dataclasses import dataclass

import httpx
import pytest
from conftest import Server
from fakes.fake_llm import FakeLLM, Reply
from support.api import (
    UNREAD_GOAL_EXTRACTION,
    UNREAD_GOAL_TASK,
    Event,
    assert_problem,
    backend_params,
    create_keys,
    launch,
    new_databases,
    wait_status,
    wait_up,
)
from support.slow import blocksworld_only, wait_for

from app.api.event_streams import POLL_S

PER_KEY, OVERALL, LIFETIME_S = 4, 6, 2.0
SLOW_MODEL_DELAY_S = 500.0
"""Longer than the module runs: the job the slow model works on stays ``running``."""
HEALTHZ_BOUND_S = 3.0


@dataclass
class Served:
    server: Server
    keys: list[str]
    """Keys of one tenant ("ops"); none where the server runs without authentication."""
    running: str
    """A job the slow system works on for the whole module."""

    def client(self, which: int = 0) -> httpx.Client:
        if not self.keys:
            return self.server.client()
        return self.server.client(headers={"Authorization": f"Bearer {self.keys[which]}"})


@dataclass
class Servers:
    capped: Served
    """Small caps, the default lifetime, two keys."""
    short: Served
    """The default caps, a lifetime of ``LIFETIME_S``, no authentication (the caller counted
    by its address)."""


@pytest.fixture(scope="module", params=backend_params())
def servers(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
            ) -> Iterator[Servers]:
    backend = str(request.param)
    base = tmp_path_factory.mktemp(f"streams-{backend}")
    with FakeLLM() as fake:
        fake.set_default(Reply.json({"analysis": "", "extraction": UNREAD_GOAL_EXTRACTION},
                                    delay_s=SLOW_MODEL_DELAY_S))
        env = {"DUPLEX_SLOW_LLM_BASE_URL": fake.url, "DUPLEX_LLM_TIMEOUT_S": "600",
               "DUPLEX_LLM_MAX_RETRIES": "0", "DUPLEX_WORKER_CONCURRENCY": "1",
               "DUPLEX_DOMAINS_DIR": str(blocksworld_only(base))}
        # Each CLI run costs seconds of CPU: SQLite is migrated by the first key's creation.
        capped_db, short_db = new_databases(backend, [base / "capped", base / "short"],
                                            migrate=backend == "postgres")
        keys = create_keys(capped_db, ("ops", False))
        capped = launch(base / "capped", capped_db, {
            **env, "DUPLEX_AUTH": "keys", "DUPLEX_SSE_MAX_STREAMS_PER_KEY": str(PER_KEY),
            "DUPLEX_SSE_MAX_STREAMS": str(OVERALL)})
        short = launch(base / "short", short_db, {
            **env, "DUPLEX_AUTH": "none", "DUPLEX_SSE_MAX_STREAM_S": str(LIFETIME_S)})
        try:
            keys += create_keys(capped_db, ("ops", False))  # while the servers start
            bundle = [Served(wait_up(capped), keys, ""), Served(wait_up(short), [], "")]
            for served in bundle:
                with served.client() as client:
                    served.running = _new_job(client)
                    wait_status(client, served.running, "running", timeout_s=60.0)
            yield Servers(*bundle)
        finally:
            capped.stop()
            short.stop()


def _new_job(client: httpx.Client) -> str:
    """A job that the fast path hands to the slow system (202)."""
    task = f"Request ref r{uuid.uuid4().hex[:10]}. {UNREAD_GOAL_TASK}"
    response = client.post("/v1/plans", json={"domain": "blocksworld", "task": task})
    assert response.status_code == 202, response.text
    return str(response.json()["id"])


class Stream:
    """An open event stream, read an event at a time."""

    def __init__(self, response: httpx.Response) -> None:
        self.response = response
        self._lines = response.iter_lines()

    def next_event(self) -> Event | None:
        """The next event, or None where the server ended the stream."""
        fields: dict[str, str] = {}
        data: list[str] = []
        for line in self._lines:
            if line == "":
                if data:
                    return Event(fields.get("event", "message"), json.loads("\n".join(data)),
                                 fields.get("id"))
                continue
            name, _, value = line.partition(":")
            if name == "data":
                data.append(value.removeprefix(" "))
            elif name:
                fields[name] = value.removeprefix(" ")
        return None

    def rest(self) -> list[Event]:
        """Every event up to the server's end of the stream."""
        events: list[Event] = []
        while (event := self.next_event()) is not None:
            events.append(event)
        return events


def _open(stack: ExitStack, client: httpx.Client, job_id: str) -> Stream:
    """Open a stream and read its first status event: the server counts it from then on."""
    response = stack.enter_context(client.stream("GET", f"/v1/jobs/{job_id}/events",
                                                 timeout=httpx.Timeout(30.0)))
    assert response.status_code == 200, response.read()
    stream = Stream(response)
    while (event := stream.next_event()) is not None and event.event != "status":
        pass
    assert event is not None and event.data["id"] == job_id, "the stream ended before its status"
    return stream


def _refused(client: httpx.Client, job_id: str) -> httpx.Response:
    """Ask for a stream that must be refused: the response, read (closed if it was not)."""
    with client.stream("GET", f"/v1/jobs/{job_id}/events", timeout=30.0) as response:
        assert response.status_code != 200, "a stream past the cap was opened"
        response.read()
        return response


def _assert_capped(response: httpx.Response, scope: str, limit: int) -> None:
    body = assert_problem(response, 429, "too_many_streams")
    assert int(response.headers["retry-after"]) >= 1
    assert body["scope"] == scope and body["limit"] == limit, body


def _healthz_s(server: Server) -> float:
    started = time.monotonic()
    assert httpx.get(server.url + "/healthz", timeout=30).status_code == 200
    return time.monotonic() - started


def _polls(served: Served) -> float:
    with served.client() as reader:
        text = reader.get("/metrics").raise_for_status().text
    match = re.search(r"^duplex_sse_polls_total (\S+)$", text, re.MULTILINE)
    return float(match.group(1)) if match else 0.0


def test_streams_past_the_per_key_cap_get_429_with_retry_after(servers: Servers) -> None:
    served = servers.capped
    with ExitStack() as stack, served.client(0) as one, served.client(1) as two:
        streams = [_open(stack, one, served.running) for _ in range(PER_KEY)]
        _assert_capped(_refused(one, served.running), "key", PER_KEY)
        # Another key (of the same tenant) is counted on its own.
        streams.append(_open(stack, two, served.running))
        # A stream its client closes frees its slot.
        streams[0].response.close()
        wait_for(lambda: _try_open(one, served.running), 10.0, "the closed stream's slot stayed taken")


def _try_open(client: httpx.Client, job_id: str) -> bool:
    with client.stream("GET", f"/v1/jobs/{job_id}/events", timeout=30.0) as response:
        return response.status_code == 200


def test_streams_past_the_overall_cap_get_429_and_the_server_stays_responsive(
        servers: Servers) -> None:
    served = servers.capped
    with ExitStack() as stack, served.client(0) as one, served.client(1) as two:
        # Kept referenced: a dropped stream's line iterator closes its connection.
        streams = ([_open(stack, one, served.running) for _ in range(PER_KEY)]
                   + [_open(stack, two, served.running) for _ in range(OVERALL - PER_KEY)])
        # Key two holds fewer than its own cap: the server's cap refuses it.
        _assert_capped(_refused(two, served.running), "server", OVERALL)

        # A flood of stream requests is refused, and the probes and the API still answer.
        statuses: list[int] = []

        def ask() -> None:
            statuses.append(_refused(two, served.running).status_code)

        flood = [threading.Thread(target=ask) for _ in range(30)]
        for thread in flood:
            thread.start()
        assert _healthz_s(served.server) < HEALTHZ_BOUND_S
        for thread in flood:
            thread.join(timeout=60)
        assert statuses == [429] * 30
        assert len(streams) == OVERALL
        started = time.monotonic()
        assert one.get("/v1/jobs").status_code == 200
        assert time.monotonic() - started < HEALTHZ_BOUND_S


def test_one_database_poll_per_job_whatever_its_number_of_streams(servers: Servers) -> None:
    served = servers.capped
    with ExitStack() as stack, served.client(0) as one, served.client(1) as two:
        job_id = _new_job(one)  # queued behind the running job
        # The whole process cap on this one job: no other stream, so no other poll, runs.
        streams = ([_open(stack, one, job_id) for _ in range(PER_KEY)]
                   + [_open(stack, two, job_id) for _ in range(OVERALL - PER_KEY)])
        assert _healthz_s(served.server) < HEALTHZ_BOUND_S
        window_s = 4.0
        before = _polls(served)
        time.sleep(window_s)
        polled = _polls(served) - before
        # One stream's rate (one poll each POLL_S), not one per stream (six times that).
        assert 1 <= polled <= window_s / POLL_S + 3, polled

        # The shared poll still tells every stream: cancelling the queued job ends them all.
        assert one.delete(f"/v1/jobs/{job_id}").json()["status"] == "cancelled"
        for stream in streams:
            events = stream.rest()
            assert [e.event for e in events][-2:] == ["status", "end"], events
            assert events[-1].data["status"] == events[-2].data["status"] == "cancelled"


def test_a_stream_ends_at_its_lifetime_with_a_retry_hint(servers: Servers) -> None:
    served = servers.short
    with served.client(0) as client:
        started = time.monotonic()
        lines: list[str] = []
        with client.stream("GET", f"/v1/jobs/{served.running}/events", timeout=20.0) as response:
            assert response.status_code == 200
            for line in response.iter_lines():
                lines.append(line)
                assert time.monotonic() - started < 30.0, f"the stream did not end: {lines[-4:]}"
        elapsed = time.monotonic() - started
        assert elapsed >= LIFETIME_S - 0.1, lines[-4:]
        fields = [line for line in lines if line and not line.startswith(":")]
        assert "event: status" in fields, lines  # it streamed the job before it ended
        assert "event: end" not in fields, lines  # the job is not final: no end event
        assert re.fullmatch(r"retry: \d+", fields[-1]), fields[-4:]
        # The client reconnects (its slot was freed) and is streamed the job again.
        with ExitStack() as stack:
            assert _open(stack, client, served.running).response.status_code == 200
