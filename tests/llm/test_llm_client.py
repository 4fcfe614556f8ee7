"""The LLM client over real HTTP against the scripted fake server (tests/fakes/fake_llm.py)."""

from __future__ import annotations

import asyncio
import dataclasses
import json
import random
import socket
import ssl
import subprocess
import sys
from collections.abc import AsyncIterator
from datetime import UTC, datetime, timedelta
from email.utils import format_datetime
from pathlib import Path
from typing import Any

import fakes.fake_llm as fake_llm_server
import httpx
import pytest
from fakes.fake_llm import FakeLLM, Reply

from app.llm import (
    JSONExtractionError,
    LLMCallRecord,
    LLMClient,
    LLMConfig,
    LLMTransientError,
    estimate_tokens,
    extract_json,
)
from app.llm.retry import MIN_TRY_S, RETRY_AFTER_CAP_S
from app.llm.tokens import (
    COMPLETION_BASE_TOKENS,
    COMPLETION_TOKENS_PER_CHAR,
    DEFAULT_MAX_COMPLETION_TOKENS,
    completion_token_bound,
)
from app.llm.transport import KeepAliveTransport

# The server's own fixture, bound here so this file runs without a conftest importing it.
fake_llm = fake_llm_server.fake_llm

SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "objects": {"type": "array", "items": {"type": "object"}},
        "init": {"type": "array"},
        "goal": {"type": "array"},
    },
    "required": ["objects", "init", "goal"],
    "additionalProperties": False,
}
EXTRACTION: dict[str, Any] = {
    "objects": [{"name": "b1", "type": "block"}, {"name": "b2", "type": "block"}],
    "init": [{"predicate": "on", "args": ["b1", "b2"]}],
    "goal": [{"predicate": "on", "args": ["b2", "b1"]}],
}
MESSAGES = (
    {"role": "system", "content": "You extract planning facts."},
    {"role": "user", "content": "Put b2 on b1; b1 is on b2 now."},
)


class SleepRecorder:
    """An injected sleep: records the delays asked for instead of waiting them out."""

    def __init__(self) -> None:
        self.delays: list[float] = []

    async def __call__(self, delay: float) -> None:
        self.delays.append(delay)


# Loading the CA bundle costs ~80 ms a client; the tests speak plain HTTP, so load it once.
SSL_CONTEXT = ssl.create_default_context()


@pytest.fixture(params=["keepalive", "httpx"])
async def http(request: pytest.FixtureRequest) -> AsyncIterator[httpx.AsyncClient]:
    """Every client test runs on the service's transport and on httpx's own: the client's
    behaviour must not depend on which carries it."""
    transport = (KeepAliveTransport(fallback=httpx.AsyncHTTPTransport(verify=SSL_CONTEXT))
                 if request.param == "keepalive" else None)
    async with httpx.AsyncClient(verify=SSL_CONTEXT, transport=transport) as client:
        yield client


@pytest.fixture
def sleeps() -> SleepRecorder:
    return SleepRecorder()


def make_client(
    base_url: str, http: httpx.AsyncClient, sleeps: SleepRecorder, **config: Any
) -> LLMClient:
    settings = LLMConfig(base_url=base_url, model="fake-small", **config)
    return LLMClient(settings, http, sleep=sleeps, rng=random.Random(7))


def formats(fake: FakeLLM) -> list[str | None]:
    return [request.response_format for request in fake.completion_requests]


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


# --- structured output and its fallbacks ---------------------------------------------------


async def test_json_schema_answer_is_parsed_and_the_request_is_greedy_and_authenticated(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.json(EXTRACTION).with_usage(321, 54))
    client = make_client(fake_llm.url, http, sleeps, api_key="sk-test", max_tokens=512)

    record = await client.complete_json(MESSAGES, schema=SCHEMA, schema_name="blocks world")

    assert record.ok and record.parsed == EXTRACTION
    assert record.raw_response == json.dumps(EXTRACTION)
    assert record.response_format == "json_schema"
    assert (record.prompt_tokens, record.completion_tokens) == (321, 54)
    assert (record.status_code, record.retries, record.error) == (200, 0, None)
    assert record.messages == MESSAGES
    assert record.started_at.tzinfo is UTC and record.latency_s > 0
    (request,) = fake_llm.completion_requests
    assert request.method == "POST" and request.path == "/v1/chat/completions"
    assert request.headers["authorization"] == "Bearer sk-test"
    body = request.body
    assert body is not None
    assert body["model"] == "fake-small" and body["temperature"] == 0
    assert body["max_tokens"] == 512
    assert body["messages"] == list(MESSAGES)
    assert body["response_format"] == {
        "type": "json_schema",
        "json_schema": {"name": "blocks_world", "schema": SCHEMA, "strict": True},
    }


async def test_no_api_key_sends_no_authorization_header(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.json(EXTRACTION))
    await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert "authorization" not in fake_llm.completion_requests[0].headers


async def test_falls_back_to_json_object_and_remembers_it(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.reject_json_schema = True
    fake_llm.set_default(Reply.json(EXTRACTION))
    client = make_client(fake_llm.url, http, sleeps)

    first = await client.complete_json(MESSAGES, schema=SCHEMA)
    second = await client.complete_json(MESSAGES, schema=SCHEMA)

    assert first.parsed == EXTRACTION and first.response_format == "json_object"
    assert second.parsed == EXTRACTION and second.response_format == "json_object"
    assert formats(fake_llm) == ["json_schema", "json_object", "json_object"]
    assert first.retries == 0  # a format fallback is not a retry
    assert not sleeps.delays
    assert client.known_format() == "json_object"
    # json_object only guarantees syntax: the schema rides along in the system prompt.
    system = first.messages[0]["content"]
    assert system.startswith("You extract planning facts.")
    assert "JSON Schema" in system and '"additionalProperties"' in system


async def test_falls_back_to_text_with_the_schema_in_the_prompt_and_remembers_it(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.reject_json_schema = fake_llm.reject_json_object = True
    fake_llm.set_default(Reply.json(EXTRACTION))
    client = make_client(fake_llm.url, http, sleeps)

    first = await client.complete_json(MESSAGES, schema=SCHEMA)
    second = await client.complete_json(MESSAGES, schema=SCHEMA)

    assert formats(fake_llm) == ["json_schema", "json_object", None, None]
    assert first.response_format == second.response_format == "text"
    assert first.parsed == second.parsed == EXTRACTION
    sent = fake_llm.completion_requests[-1].body
    assert sent is not None and "response_format" not in sent
    assert json.loads(sent["messages"][0]["content"].split("JSON Schema:\n", 1)[1]) == SCHEMA
    # The knowledge lives in the client instance, not in the module.
    fresh = make_client(fake_llm.url, http, sleeps)
    assert fresh.known_format() == "json_schema"


async def test_a_422_naming_response_format_also_falls_back(
    http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    with FakeLLM(reject_json_schema=True, reject_status=422) as fake:
        fake.set_default(Reply.json(EXTRACTION))
        record = await make_client(fake.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
        assert record.parsed == EXTRACTION and formats(fake) == ["json_schema", "json_object"]


async def test_a_bare_400_on_the_first_json_schema_try_falls_back(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.error(400, "Bad Request"), Reply.json(EXTRACTION))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.ok and record.response_format == "json_object"
    assert formats(fake_llm) == ["json_schema", "json_object"]


async def test_a_400_once_json_schema_works_is_final_and_not_retried(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    too_long = {"error": {"message": "maximum context length is 4096 tokens"}}
    fake_llm.queue(Reply.json(EXTRACTION), Reply.error(400, too_long))
    client = make_client(fake_llm.url, http, sleeps)
    assert (await client.complete_json(MESSAGES, schema=SCHEMA)).ok

    record = await client.complete_json(MESSAGES, schema=SCHEMA)

    assert formats(fake_llm) == ["json_schema", "json_schema"]
    assert record.status_code == 400 and not record.transient and record.retries == 0
    assert record.error is not None and "maximum context length" in record.error
    assert record.raw_response is None and record.parsed is None
    assert not sleeps.delays
    with pytest.raises(Exception, match="maximum context length") as raised:
        record.raise_for_error()
    assert not isinstance(raised.value, LLMTransientError)


async def test_no_schema_asks_for_json_object(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue({"analysis": "ok", "extraction": EXTRACTION})
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=None)
    assert record.parsed == {"analysis": "ok", "extraction": EXTRACTION}
    assert formats(fake_llm) == ["json_object"]


# --- tolerant parsing, exactly what came back recorded --------------------------------------

TOLERATED = {
    "fenced": "```json\n" + json.dumps(EXTRACTION, indent=2) + "\n```",
    "prose around": "Here is the extraction:\n" + json.dumps(EXTRACTION) + "\nHope this helps!",
    "trailing commas": (
        '{"objects": [{"name": "b1", "type": "block",}, {"name": "b2", "type": "block"},],\n'
        ' "init": [{"predicate": "on", "args": ["b1", "b2",]}],\n'
        ' "goal": [{"predicate": "on", "args": ["b2", "b1"]},],}'
    ),
    "reasoning first": "<think>b1 is on b2, {so} the goal...</think>\n" + json.dumps(EXTRACTION),
    "fence with prose": "Sure.\n```\n" + json.dumps(EXTRACTION) + "\n```\nDone.",
}


@pytest.mark.parametrize("content", TOLERATED.values(), ids=TOLERATED.keys())
async def test_tolerant_parsing_keeps_the_raw_answer(
    content: str, fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.text(content))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.parsed == EXTRACTION and record.parse_error is None
    assert record.raw_response == content


@pytest.mark.parametrize(
    ("reply", "reason"),
    [
        (Reply.malformed(), "malformed JSON"),
        (Reply.truncated(EXTRACTION), "finish_reason=length"),
        (Reply.text("I cannot help with blocks."), "no JSON object"),
    ],
    ids=["malformed", "truncated", "prose only"],
)
async def test_unparseable_answers_are_recorded_with_a_parse_error(
    reply: Reply, reason: str, fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(reply)
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.error is None and record.status_code == 200 and not record.ok
    assert record.parsed is None
    assert record.parse_error is not None and reason in record.parse_error
    assert record.raw_response == reply.content
    assert len(fake_llm.completion_requests) == 1  # a bad answer is the repair loop's job


async def test_null_content_is_an_error_not_a_parse_error(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.text(None))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.error == "the answer has no message content" and not record.transient
    assert record.raw_response is None


# --- retries -------------------------------------------------------------------------------


async def test_429_honours_retry_after_seconds(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.error(429, "slow down", retry_after=2), Reply.json(EXTRACTION))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.parsed == EXTRACTION and record.retries == 1
    assert sleeps.delays == [2.0]


async def test_retry_after_as_http_date_and_capped(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    soon = format_datetime(datetime.now(UTC) + timedelta(seconds=5), usegmt=True)
    fake_llm.queue(
        Reply.error(503, "maintenance", retry_after=soon),
        Reply.error(429, "quota", retry_after=3600),
        Reply.json(EXTRACTION),
    )
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.ok and record.retries == 2
    date_delay, capped = sleeps.delays
    assert 3.0 < date_delay <= 5.0
    assert capped == RETRY_AFTER_CAP_S


async def test_5xx_is_retried_with_growing_jittered_backoff(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(
        Reply.error(502, "bad gateway"), Reply.error(500, "oops"), Reply.json(EXTRACTION)
    )
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.parsed == EXTRACTION and record.retries == 2 and record.status_code == 200
    first, second = sleeps.delays
    assert 0.25 <= first <= 0.5 and 0.5 <= second <= 1.0


async def test_5xx_storm_ends_in_a_transient_error_record(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.set_default(Reply.error(503, {"error": {"message": "overloaded"}}))
    client = make_client(fake_llm.url, http, sleeps, max_retries=2)
    record = await client.complete_json(MESSAGES, schema=SCHEMA)
    assert len(fake_llm.completion_requests) == 3 and record.retries == 2
    assert record.status_code == 503 and record.transient
    assert record.error is not None and "overloaded" in record.error
    assert formats(fake_llm) == ["json_schema"] * 3  # a 5xx is not a format rejection
    with pytest.raises(LLMTransientError):
        record.raise_for_error()


async def test_other_4xx_is_not_retried(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.set_default(Reply.error(401, {"error": {"message": "invalid api key"}}))
    record = await make_client(fake_llm.url, http, sleeps).complete_text(MESSAGES)
    assert len(fake_llm.completion_requests) == 1 and not sleeps.delays
    assert record.status_code == 401 and not record.transient and record.retries == 0


async def test_timeout_is_retried_then_recorded_as_transient(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.json(EXTRACTION, delay_s=2.0), Reply.json(EXTRACTION))
    client = make_client(fake_llm.url, http, sleeps, timeout_s=0.2)
    recovered = await client.complete_json(MESSAGES, schema=SCHEMA)
    assert recovered.parsed == EXTRACTION and recovered.retries == 1

    fake_llm.set_default(Reply.json(EXTRACTION, delay_s=2.0))
    slow = make_client(fake_llm.url, http, sleeps, timeout_s=0.2, max_retries=0)
    record = await slow.complete_json(MESSAGES, schema=SCHEMA)
    assert record.error == "timeout after 0.2 s" and record.transient
    assert record.status_code is None and record.raw_response is None
    assert 0.15 < record.latency_s < 1.5


async def test_dropped_connection_is_retried(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.dropped(), Reply.json(EXTRACTION))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.parsed == EXTRACTION and record.retries == 1 and len(sleeps.delays) == 1


async def test_connection_refused_is_a_transient_error(
    http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    url = f"http://127.0.0.1:{free_port()}/v1"
    record = await make_client(url, http, sleeps, max_retries=2).complete_json(
        MESSAGES, schema=SCHEMA
    )
    assert record.transient and record.status_code is None and record.retries == 2
    assert record.error is not None and record.error.startswith("connection error: ConnectError")
    assert len(sleeps.delays) == 2


async def test_on_waiting_fires_once_the_request_is_sent_before_the_answer(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.json(EXTRACTION, delay_s=0.5))
    loop = asyncio.get_running_loop()
    started = loop.time()
    fired: list[float] = []
    record = await make_client(fake_llm.url, http, sleeps).complete_json(
        MESSAGES, schema=SCHEMA, on_waiting=lambda: fired.append(loop.time() - started))
    ended = loop.time() - started
    assert record.parsed == EXTRACTION
    # Once, at the send: well before the answer, which took its 0.5 s.
    assert len(fired) == 1 and fired[0] < 0.25 and ended >= 0.5


async def test_on_waiting_fires_before_a_retry_when_nothing_could_be_sent(
    http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    url = f"http://127.0.0.1:{free_port()}/v1"
    fired: list[int] = []
    record = await make_client(url, http, sleeps, max_retries=1).complete_json(
        MESSAGES, schema=SCHEMA, on_waiting=lambda: fired.append(len(sleeps.delays)))
    assert record.transient and record.retries == 1
    assert fired == [0]  # before the one backoff sleep: no request ever left


# --- max_tokens and the call's budget -------------------------------------------------------


class FakeTime:
    """An injected clock and sleep: a sleep moves the clock on instead of waiting."""

    def __init__(self) -> None:
        self.now = 1000.0
        self.delays: list[float] = []

    def clock(self) -> float:
        return self.now

    async def sleep(self, delay: float) -> None:
        self.delays.append(delay)
        self.now += delay


def test_the_completion_bound_grows_with_the_task_and_the_schema_text_and_is_capped() -> None:
    assert completion_token_bound(SCHEMA, 0) == COMPLETION_BASE_TOKENS
    assert completion_token_bound(None, 0) == COMPLETION_BASE_TOKENS
    # Arrays scale with the task, not with their maxItems: an extraction schema adds nothing.
    assert completion_token_bound(SCHEMA, 100) == COMPLETION_BASE_TOKENS + round(
        100 * COMPLETION_TOKENS_PER_CHAR)
    assert completion_token_bound(SCHEMA, 200) > completion_token_bound(SCHEMA, 100)
    # Free text the schema allows outside arrays (a repair's analysis) is room the answer needs.
    repair = {"type": "object", "properties": {
        "analysis": {"type": "string", "maxLength": 2000}, "extraction": SCHEMA}}
    assert completion_token_bound(repair, 100) - completion_token_bound(SCHEMA, 100) == 667
    assert completion_token_bound(SCHEMA, 10**6) == DEFAULT_MAX_COMPLETION_TOKENS
    assert completion_token_bound(SCHEMA, 10**6, ceiling=300) == 300
    with pytest.raises(ValueError, match="ceiling"):
        completion_token_bound(SCHEMA, 10, ceiling=0)


async def test_every_call_sends_max_tokens_from_its_schema_and_task_size(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.set_default(Reply.json(EXTRACTION))
    client = make_client(fake_llm.url, http, sleeps)
    short = await client.complete_json(MESSAGES, schema=SCHEMA)
    long_task = ({"role": "user", "content": "b1 is on b2. " * 40},)
    longer = await client.complete_json(long_task, schema=SCHEMA)
    given = await client.complete_json(MESSAGES, schema=SCHEMA, task_chars=250)
    text = await client.complete_text(MESSAGES)
    sent = [request.body["max_tokens"] for request in fake_llm.completion_requests
            if request.body is not None]
    # Without task_chars the task is the last user message (the system prompt is per domain).
    expected = [completion_token_bound(SCHEMA, len(MESSAGES[-1]["content"])),
                completion_token_bound(SCHEMA, len(long_task[0]["content"])),
                completion_token_bound(SCHEMA, 250),
                completion_token_bound(None, len(MESSAGES[-1]["content"]))]
    assert sent == expected and sent[1] > sent[0]
    assert [r.max_tokens for r in (short, longer, given, text)] == expected
    assert client.max_tokens_for(SCHEMA, 250) == expected[2]
    assert short.to_json()["max_tokens"] == expected[0]


async def test_the_configured_max_tokens_caps_every_call(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.set_default(Reply.json(EXTRACTION))
    client = make_client(fake_llm.url, http, sleeps, max_tokens=600)
    await client.complete_json(MESSAGES, schema=SCHEMA, task_chars=5000)
    await client.complete_text(MESSAGES)
    assert [r.body["max_tokens"] for r in fake_llm.completion_requests if r.body] == [600, 600]


async def test_an_answer_cut_at_max_tokens_is_a_parse_error_that_names_the_bound(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.truncated(EXTRACTION))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(
        MESSAGES, schema=SCHEMA, task_chars=10)
    bound = completion_token_bound(SCHEMA, 10)
    assert record.error is None and record.parsed is None and record.finish_reason == "length"
    assert record.parse_error is not None
    assert f"(the answer hit max_tokens={bound}: finish_reason=length)" in record.parse_error


@pytest.mark.parametrize("content", [
    '{"objects": [{"name": "\\ud800", "type": "block"}], "init": [], "goal": []}',  # an escape
    '{"objects": [{"name": "\ud800", "type": "block"}], "init": [], "goal": []}',  # the char
], ids=["escaped", "raw"])
async def test_an_answer_holding_a_lone_surrogate_is_refused_and_stored_escaped(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder, content: str
) -> None:
    fake_llm.queue(Reply.text(content))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    assert record.error is None and record.parsed is None
    assert record.parse_error is not None and "not valid UTF-8" in record.parse_error
    assert record.raw_response is not None
    record.raw_response.encode("utf-8")  # storable: the history write cannot fail on it


async def test_a_timed_out_try_is_not_repeated_when_timeouts_are_not_retried(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.set_default(Reply.json(EXTRACTION, delay_s=3.0))
    client = make_client(fake_llm.url, http, sleeps, timeout_s=0.3, max_retries=3,
                         retry_timeouts=False)
    record = await client.complete_json(MESSAGES, schema=SCHEMA)
    assert len(fake_llm.completion_requests) == 1 and not sleeps.delays
    assert record.transient and record.retries == 0 and record.status_code is None
    assert record.error == ("timeout after 0.3 s; a timed-out try is not repeated within this "
                            "call")
    assert record.latency_s < 1.5


async def test_the_budget_cuts_a_try_short_of_its_timeout(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.set_default(Reply.json(EXTRACTION, delay_s=5.0))
    client = make_client(fake_llm.url, http, sleeps, timeout_s=60, max_retries=3,
                         budget_s=0.5)
    record = await client.complete_json(MESSAGES, schema=SCHEMA)
    assert 0.4 < record.latency_s < 2.0
    assert record.transient and len(fake_llm.completion_requests) == 1
    assert record.error is not None
    assert record.error.startswith("timeout after 0.5 s, the end of the call's 0.5 s budget")


async def test_5xx_is_retried_only_while_the_budget_leaves_room_for_a_try(
    fake_llm: FakeLLM, http: httpx.AsyncClient
) -> None:
    fake_llm.set_default(Reply.error(503, "overloaded"))
    fake_time = FakeTime()
    budget = 4.0
    client = LLMClient(
        LLMConfig(base_url=fake_llm.url, model="fake-small", max_retries=10, budget_s=budget),
        http, sleep=fake_time.sleep, clock=fake_time.clock, rng=random.Random(7))
    record = await client.complete_json(MESSAGES, schema=SCHEMA)
    waited = sum(fake_time.delays)
    # Some retries (the backoff starts at 0.25-0.5 s), not the ten allowed, and every try
    # started with at least MIN_TRY_S of the budget left.
    assert 2 <= record.retries < 10 and record.retries == len(fake_time.delays)
    assert len(fake_llm.completion_requests) == record.retries + 1
    assert waited + MIN_TRY_S <= budget
    assert record.transient and record.status_code == 503
    assert record.error is not None
    assert record.error.endswith(f"no time left in the call's {budget:g} s budget for another try")


async def test_a_429_within_the_budget_is_retried(
    fake_llm: FakeLLM, http: httpx.AsyncClient
) -> None:
    fake_llm.queue(Reply.error(429, "slow down", retry_after=2), Reply.json(EXTRACTION))
    fake_time = FakeTime()
    client = LLMClient(
        LLMConfig(base_url=fake_llm.url, model="fake-small", budget_s=5.0, retry_timeouts=False),
        http, sleep=fake_time.sleep, clock=fake_time.clock)
    record = await client.complete_json(MESSAGES, schema=SCHEMA)
    assert record.parsed == EXTRACTION and record.retries == 1 and fake_time.delays == [2.0]


async def test_a_retry_after_beyond_the_budget_ends_the_call_at_once(
    fake_llm: FakeLLM, http: httpx.AsyncClient
) -> None:
    fake_llm.set_default(Reply.error(429, "slow down", retry_after=4))
    fake_time = FakeTime()
    client = LLMClient(
        LLMConfig(base_url=fake_llm.url, model="fake-small", budget_s=3.0), http,
        sleep=fake_time.sleep, clock=fake_time.clock)
    record = await client.complete_json(MESSAGES, schema=SCHEMA)
    assert not fake_time.delays and record.retries == 0 and record.status_code == 429
    assert len(fake_llm.completion_requests) == 1


async def test_no_format_fallback_starts_once_the_budget_is_spent(
    fake_llm: FakeLLM, http: httpx.AsyncClient
) -> None:
    fake_llm.reject_json_schema = True
    fake_llm.set_default(Reply.json(EXTRACTION))
    fake_time = FakeTime()

    def clock() -> float:
        fake_time.now += 0.6  # every reading: the rejected try "took" the budget's time
        return fake_time.now

    client = LLMClient(LLMConfig(base_url=fake_llm.url, model="fake-small", budget_s=1.0),
                       http, sleep=fake_time.sleep, clock=clock)
    record = await client.complete_json(MESSAGES, schema=SCHEMA)
    assert formats(fake_llm) == ["json_schema"]
    assert record.status_code == 400 and record.parsed is None
    assert record.error is not None and record.error.endswith(
        "no time left in the call's 1 s budget to try another response_format")


def test_config_rejects_a_nonsense_budget_or_bound() -> None:
    with pytest.raises(ValueError, match="budget_s"):
        LLMConfig(base_url="http://x/v1", model="m", budget_s=0)
    with pytest.raises(ValueError, match="max_tokens"):
        LLMConfig(base_url="http://x/v1", model="m", max_tokens=0)


# --- text calls, scripting, records ----------------------------------------------------------


async def test_complete_text_returns_the_plain_answer(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    plan = "(unstack b1 b2)\n(put-down b1)\n(pick-up b2)\n(stack b2 b1)\n"
    fake_llm.when("b2 on b1", Reply.text(plan))
    record = await make_client(fake_llm.url, http, sleeps).complete_text(MESSAGES)
    assert record.raw_response == plan and record.parsed is None and record.ok
    assert record.response_format == "text" and formats(fake_llm) == [None]
    assert record.messages == MESSAGES


async def test_answers_computed_from_the_request_and_matched_by_rule(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    def echo(request: dict[str, Any]) -> dict[str, Any]:
        return {"model": request["model"], "said": request["messages"][-1]["content"]}

    fake_llm.set_default(echo)
    fake_llm.when("special", Reply.json({"special": True}), times=1)
    client = make_client(fake_llm.url, http, sleeps)
    first = await client.complete_json([{"role": "user", "content": "special one"}], schema=SCHEMA)
    second = await client.complete_json([{"role": "user", "content": "special two"}], schema=SCHEMA)
    assert first.parsed == {"special": True}
    assert second.parsed == {"model": "fake-small", "said": "special two"}


async def test_concurrent_calls_share_one_http_client(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.set_default(lambda request: {"n": int(request["messages"][-1]["content"])})
    client = make_client(fake_llm.url, http, sleeps)
    records = await asyncio.gather(
        *(
            client.complete_json([{"role": "user", "content": str(n)}], schema=None)
            for n in range(24)
        )
    )
    assert [record.parsed for record in records] == [{"n": n} for n in range(24)]


async def test_record_is_frozen_and_serialises(
    fake_llm: FakeLLM, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    fake_llm.queue(Reply.json(EXTRACTION))
    record = await make_client(fake_llm.url, http, sleeps).complete_json(MESSAGES, schema=SCHEMA)
    data = json.loads(json.dumps(record.to_json()))
    assert data["parsed"] == EXTRACTION and data["response_format"] == "json_schema"
    assert data["messages"] == list(MESSAGES) and data["transient"] is False
    assert datetime.fromisoformat(data["started_at"]) == record.started_at
    assert isinstance(record, LLMCallRecord)
    with pytest.raises(dataclasses.FrozenInstanceError):
        record.retries = 5  # type: ignore[misc]


def test_config_rejects_nonsense() -> None:
    with pytest.raises(ValueError, match="timeout_s"):
        LLMConfig(base_url="http://x/v1", model="m", timeout_s=0)
    with pytest.raises(ValueError, match="max_retries"):
        LLMConfig(base_url="http://x/v1", model="m", max_retries=-1)


async def test_fake_runs_as_a_process_from_a_script_file(
    tmp_path: Path, http: httpx.AsyncClient, sleeps: SleepRecorder
) -> None:
    script = {
        "reject_json_schema": True,
        "queue": [{"error": 503, "body": "warming up", "retry_after": "0.5"}],
        "rules": [{"match": "goal", "answer": {"json": {"goal": []}}}],
        "default": {"json": EXTRACTION, "usage": [11, 7]},
    }
    path = tmp_path / "script.json"
    path.write_text(json.dumps(script), encoding="utf-8")
    server = Path(__file__).resolve().parents[1] / "fakes" / "fake_llm.py"
    command = [sys.executable, str(server), "--port", "0", "--script", str(path)]
    with subprocess.Popen(command, stdout=subprocess.PIPE, text=True) as process:
        try:
            assert process.stdout is not None
            line = process.stdout.readline()
            assert line.startswith("listening on http://127.0.0.1:"), line
            client = make_client(line.split()[-1], http, sleeps)
            first = await client.complete_json(MESSAGES, schema=SCHEMA)
            goal = await client.complete_json([{"role": "user", "content": "goal?"}], schema=SCHEMA)
            stats = (await http.get(line.split()[-1].removesuffix("/v1") + "/_fake/stats")).json()
        finally:
            process.terminate()
            process.wait(timeout=10)
    # json_schema rejected, then json_object met the 503 (retried after 0.5 s), then the default.
    assert first.parsed == EXTRACTION and first.response_format == "json_object"
    assert sleeps.delays == [0.5] and first.retries == 1
    assert (first.prompt_tokens, first.completion_tokens) == (11, 7)
    assert goal.parsed == {"goal": []}
    assert stats == {"served": 5}  # json_schema rejected, 503, default; the rule; this GET
    assert process.returncode == 0


# --- the tolerant parser and the token estimate on their own -----------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('{"a": "}{", "b": "\\"]"}', {"a": "}{", "b": '"]'}),
        ('{"a": [1, 2,], "b": ",]",}', {"a": [1, 2], "b": ",]"}),
        ("Answer: [1, 2] — that is all.", [1, 2]),
        ('Same twice: {"a": 1} and again {"a": 1}', {"a": 1}),
        ('</think>{"a": 1}', {"a": 1}),
        ('\ufeff  {"a": null}  ', {"a": None}),
        ('Use [x] below:\n```json\n{"a": 2}\n```', {"a": 2}),
        # Brackets inside strings (escaped quotes too) do not count towards the depth limit.
        ('{"a": "\\"' + "[" * 80 + '"}', {"a": '"' + "[" * 80}),
        ("[" * 64 + "]" * 64, json.loads("[" * 64 + "]" * 64)),
    ],
)
def test_extract_json_accepts(text: str, expected: Any) -> None:
    assert extract_json(text) == expected


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("   ", "empty response"),
        ("no json at all [see above]", "no JSON object"),
        ('{"objects": [{"name": "b1"', "truncated JSON"),
        ('```json\n{"objects": [', "truncated JSON"),
        ('{"a" 1}', "malformed JSON"),
        ('first {"a": 1} then {"a": 2}', "ambiguous"),
        ("[" * 65 + "]" * 65, "nests deeper than 64"),
        ('{"a": "' + "[" * 80 + '", "b": ' + "[" * 65 + "]" * 65 + "}", "nests deeper than 64"),
    ],
)
def test_extract_json_rejects_with_a_reason(text: str, reason: str) -> None:
    with pytest.raises(JSONExtractionError, match=reason) as raised:
        extract_json(text)
    assert isinstance(raised.value, ValueError)


def test_estimate_tokens_is_near_real_tokenizer_counts() -> None:
    # Hand-counted with cl100k_base's pre-tokenizer: 15 tokens for the sentence, ~30 for the JSON.
    prose = "The robot picks up the red block and puts it on the blue one."
    facts = '{"predicate": "on", "args": ["b1", "b2"]}, {"predicate": "clear", "args": ["b1"]}'
    assert estimate_tokens("") == 0 and estimate_tokens("a") == 1
    assert 12 <= estimate_tokens(prose) <= 18
    assert 24 <= estimate_tokens(facts) <= 36
    assert estimate_tokens(prose * 10) >= 9 * estimate_tokens(prose)
