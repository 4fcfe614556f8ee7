"""LLM faults under load: a burst of POST /v1/plans while the fast model misbehaves.

A real ``duplex serve`` uses the scripted fake (tests/fakes/fake_llm.py) as its fast model with a 1 s
timeout and one retry. Each task carries a marker saying how the fake treats it: answers slower
than the timeout, 500s, a 429 storm with Retry-After, dropped connections, invalid JSON, a fault
and then a good answer, or a good answer at once. Every request must end in a 200 (planned) or a
202 (queued, ``extraction_error``; ``llm_timeout`` for the slow answers), never a 5xx, and within
the time the retry policy allows.
Afterwards no planner process of this server is left running.

Planner processes are told apart from those of suites running beside this one by their working
directory: every solve runs in a temporary directory, and this server's TMPDIR is the test's own.
"""

from __future__ import annotations

import os
import re
import threading
import time
from collections import Counter
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import BENCH, Server
from fakes.fake_llm import FakeLLM, Reply
from support.api import UNREAD_GOAL_EXTRACTION, UNREAD_GOAL_TASK, launch, wait_final, wait_up

from app.llm.retry import BACKOFF_BASE_S

LLM_TIMEOUT_S = 1.0
LLM_MAX_RETRIES = 1
RETRY_AFTER_S = 1
SLOW_ANSWER_S = 3.0
"""Longer than the timeout: the client gives up on it."""
BURST, CONCURRENCY = 20, 5
# What the retry policy allows one request: every try times out, and the wait between tries is
# the Retry-After (or the first backoff step, which is shorter); plus planning a three-block task
# and a busy machine.
LATENCY_BOUND_S = (LLM_TIMEOUT_S * (LLM_MAX_RETRIES + 1)
                   + max(RETRY_AFTER_S, BACKOFF_BASE_S) + 5.0)

LONG_RETRY_AFTER_S = 12
"""A Retry-After far beyond the per-call timeout."""

# fault → the fast path's expected ending: True planned (200), False queued (202).
FAULTS: dict[str, bool] = {
    "slow": False,
    "error500": False,
    "storm429": False,
    "drop": False,
    "badjson": False,
    "flaky500": True,
    "flaky429": True,
    "good": True,
}
_MARKER = re.compile(r"Ticket FAULT-(\w+)-(\d+)\.")


class FaultScript:
    """The fake's answer, chosen by the marker in the task; counts tries per task."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.tries: Counter[str] = Counter()

    def __call__(self, request: dict[str, Any]) -> Reply:
        text = " ".join(str(m.get("content", "")) for m in request.get("messages", []))
        match = _MARKER.search(text)
        if match is None:
            return Reply.error(400, "fake: no fault marker in the prompt")
        fault, key = match.group(1), match.group(0)
        with self._lock:
            self.tries[key] += 1
            first = self.tries[key] == 1
        good = Reply.json(UNREAD_GOAL_EXTRACTION)
        storm = Reply.error(429, {"error": {"message": "rate limited", "type": "rate_limit"}},
                            retry_after=str(RETRY_AFTER_S))
        answers = {
            "slow": good.with_delay(SLOW_ANSWER_S),
            "error500": Reply.error(500, "upstream exploded"),
            "storm429": storm,
            "drop": Reply.dropped(),
            "badjson": Reply.malformed(),
            "flaky500": Reply.error(503, "warming up") if first else good,
            "flaky429": storm if first else good,
            "good": good,
            # Not in the burst: these have tests of their own at the end.
            "retrylong": Reply.error(429, "slow down", retry_after=str(LONG_RETRY_AFTER_S)),
            "deep": Reply.text('{"objects": ' + "[" * 950 + "]" * 950 + "}"),
            "deeper": Reply.text("[" * 5000 + "]" * 5000),
        }
        return answers[fault]


@dataclass(frozen=True)
class Setup:
    server: Server
    fake: FakeLLM
    script: FaultScript
    tmp: Path
    """The server's TMPDIR: every planner run's working directory lies under it."""


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Setup]:
    folder = tmp_path_factory.mktemp("llm-faults")
    tmp = folder / "tmp"
    tmp.mkdir()
    script = FaultScript()
    with FakeLLM() as fake:
        fake.set_default(script)
        env = {
            "DUPLEX_FAST_LLM_BASE_URL": fake.url,
            "DUPLEX_LLM_TIMEOUT_S": str(LLM_TIMEOUT_S),
            "DUPLEX_LLM_MAX_RETRIES": str(LLM_MAX_RETRIES),
            "DUPLEX_MAX_WAIT_S": "0",
            "DUPLEX_RATE_LIMIT_PER_MINUTE": "100000",
            "DUPLEX_SLOW_PLANNER_TIME_LIMIT_S": "5",
            "TMPDIR": str(tmp),
        }
        server = wait_up(launch(folder, f"sqlite+aiosqlite:///{folder / 'duplex.db'}", env))
        try:
            yield Setup(server, fake, script, tmp)
        finally:
            server.stop()


def planner_processes(tmp: Path) -> list[str]:
    """Fast Downward processes (translator or search) working under ``tmp``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cwd = os.readlink(entry / "cwd")
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # gone meanwhile, or not ours to read
            continue
        if cwd.startswith(str(tmp)) and ("downward" in cmdline or "fast_downward" in cmdline):
            found.append(f"{entry.name}: {cmdline[:200]}")
    return found


@dataclass(frozen=True)
class Outcome:
    fault: str
    status: int
    latency_s: float
    body: dict[str, Any]


def _send(server: Server, fault: str, n: int) -> Outcome:
    task = f"{UNREAD_GOAL_TASK} Ticket FAULT-{fault}-{n}."
    started = time.monotonic()
    with httpx.Client(base_url=server.url, timeout=LATENCY_BOUND_S + 30) as client:
        response = client.post("/v1/plans", json={"domain": "blocksworld", "task": task})
    return Outcome(fault, response.status_code, time.monotonic() - started,
                   response.json() if response.headers.get("content-type", "").endswith("json")
                   else {"text": response.text})


def test_a_burst_under_llm_faults_never_5xx_never_hangs(setup: Setup) -> None:
    faults = [list(FAULTS)[i % len(FAULTS)] for i in range(BURST)]
    with ThreadPoolExecutor(max_workers=CONCURRENCY) as pool:
        outcomes = list(pool.map(lambda item: _send(setup.server, *item),
                                 [(fault, i) for i, fault in enumerate(faults)]))

    for outcome in outcomes:
        where = f"{outcome.fault}: {outcome.status} after {outcome.latency_s:.1f} s {outcome.body}"
        assert outcome.status < 500, where
        assert outcome.latency_s < LATENCY_BOUND_S, where
        if FAULTS[outcome.fault]:
            assert outcome.status == 200 and outcome.body["status"] == "succeeded", where
            assert outcome.body["plan"], where
        else:
            # No slow model here: nothing can repair it, so the failed job comes back at once.
            # An answer slower than the timeout is no bad answer: it has its own reason.
            reason = "llm_timeout" if outcome.fault == "slow" else "extraction_error"
            assert outcome.status == 200 and outcome.body["status"] == "failed", where
            assert outcome.body["failure_reason"] == reason, where
            assert outcome.body["fast"]["failure_reason"] == reason, where
            assert outcome.body["fast"]["failure_message"], where
            if outcome.fault == "slow":
                assert "raise DUPLEX_LLM_TIMEOUT_S" in outcome.body["failure_message"], where
    # The client really retried the transient faults, but not the bad JSON, and not a timeout
    # (inside the request a timed-out try is not repeated: the fast budget bounds it).
    tries = setup.script.tries
    for i, fault in enumerate(faults):
        expected = 1 if fault in ("good", "badjson", "slow") else LLM_MAX_RETRIES + 1
        assert tries[f"Ticket FAULT-{fault}-{i}."] == expected, (fault, dict(tries))

    # Every job has ended (the slow system has no model here) and keeps its fast attempt.
    with setup.server.client() as client:
        for outcome in outcomes:
            job = wait_final(client, outcome.body["id"], timeout_s=60)
            attempts = client.get(f"/v1/jobs/{job['id']}/attempts").json()["items"]
            assert attempts[0]["kind"] == "fast", attempts[0]
            calls = attempts[0]["llm_calls"]
            assert len(calls) == 1 and calls[0]["model"], attempts[0]
        assert client.get("/healthz").status_code == 200
    deadline = time.monotonic() + 10
    while planner_processes(setup.tmp) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert planner_processes(setup.tmp) == []


def test_the_planner_process_check_sees_a_running_planner(setup: Setup) -> None:
    # The check above would pass vacuously if it could not see planner processes at all: catch
    # one while it runs (floortile p10, unsolved in 15 s, with a 4 s limit), then see it gone.
    floortile = BENCH / "llmp" / "floortile"
    body = {"domain_pddl": (floortile / "domain.pddl").read_text(),
            "problem_pddl": (floortile / "p10.pddl").read_text(), "time_limit": 4}
    result: dict[str, Any] = {}

    def solve() -> None:
        with setup.server.client() as client:
            result["response"] = client.post("/v1/solve", json=body)

    worker = threading.Thread(target=solve)
    worker.start()
    seen: list[str] = []
    deadline = time.monotonic() + 4
    while not seen and time.monotonic() < deadline:
        seen = planner_processes(setup.tmp)
        time.sleep(0.05)
    worker.join(timeout=30)
    assert seen, "no planner process seen while one ran"
    assert result["response"].json()["status"] == "timeout", result["response"].text
    assert planner_processes(setup.tmp) == []


def test_a_long_retry_after_does_not_hold_the_request(setup: Setup) -> None:
    outcome = _send(setup.server, "retrylong", 0)
    assert outcome.status == 200 and outcome.body["status"] == "failed", outcome
    assert outcome.body["fast"]["failure_reason"] == "extraction_error", outcome
    assert outcome.latency_s < LATENCY_BOUND_S, outcome.latency_s


@pytest.mark.parametrize("fault", ["deep", "deeper"])
def test_an_llm_answer_nested_too_deeply_is_an_extraction_error(setup: Setup, fault: str
                                                                ) -> None:
    outcome = _send(setup.server, fault, 0)
    assert outcome.status == 200 and outcome.body["status"] == "failed", outcome
    assert outcome.body["fast"]["failure_reason"] == "extraction_error", outcome
