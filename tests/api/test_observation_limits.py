"""A large observation cannot freeze the API: one cap over the task and a text observation, one
over a structured observation, the rule extraction off the event loop, and the extractor linear
in the number of sentences.

Over real HTTP: one ``duplex serve`` (SQLite, the offline rule extractor) whose text cap is
large enough for a 100,000-character task, the size that used to hold the event loop for ten
seconds. In-process: the extractor's Python calls counted at two sizes of each hostile shape, a
measure of work that a busy machine does not blur; and the benchmark script, briefly.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from types import FrameType
from typing import Any

import httpx
import pytest
from conftest import ROOT
from support.api import P02_TASK, assert_problem, serve_sqlite, url_client

from app.config import BUILTIN_DOMAINS_DIR
from app.planning.domains.library import DomainLibrary, load_library
from app.planning.domains.spec import DomainSpec
from app.planning.rules.extractor import MAX_COUNTED_OBJECTS, extract_with_rules

MAX_TEXT = 120_000
MAX_STRUCTURED = 5_000


@pytest.fixture(scope="module")
def server_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    folder = tmp_path_factory.mktemp("observation")
    env = {"DUPLEX_MAX_TASK_CHARS": str(MAX_TEXT),
           "DUPLEX_MAX_OBSERVATION_CHARS": str(MAX_STRUCTURED),
           "DUPLEX_RATE_LIMIT_PER_MINUTE": "100000"}
    yield from serve_sqlite(folder, env)


@pytest.fixture
def client(server_url: str) -> Iterator[httpx.Client]:
    yield from url_client(server_url)


def _plan(client: httpx.Client, task: str, observation: Any) -> httpx.Response:
    return client.post("/v1/plans", json={"domain": "blocksworld", "task": task,
                                          "observation": observation})


def _jobs(client: httpx.Client) -> int:
    return len(client.get("/v1/jobs", params={"limit": 200}).json()["items"])


def test_a_text_observation_counts_toward_the_one_text_cap(client: httpx.Client) -> None:
    before = _jobs(client)
    room = MAX_TEXT - len(P02_TASK)
    over = _plan(client, P02_TASK, "x" * (room + 1))
    body = assert_problem(over, 413, "payload_too_large")
    assert str(MAX_TEXT) in body["detail"] and "together" in body["detail"]
    assert _jobs(client) == before  # refused before anything was stored
    at = _plan(client, P02_TASK, "x" * room)
    assert at.status_code in (200, 202), at.text


def test_a_structured_observation_has_its_own_cap(client: httpx.Client) -> None:
    def facts(count: int) -> dict[str, Any]:
        names = [f"b{i}" for i in range(1, count + 1)]
        return {"objects": [{"name": n} for n in names],
                "init": [{"predicate": "clear", "args": [n]} for n in names]}

    small, large = facts(3), facts(200)
    assert len(json.dumps(large, separators=(",", ":"))) > MAX_STRUCTURED
    body = assert_problem(_plan(client, P02_TASK, large), 413, "payload_too_large")
    assert str(MAX_STRUCTURED) in body["detail"]
    kept = _plan(client, P02_TASK, small)
    assert kept.status_code in (200, 202), kept.text


def _distinct(count: int) -> str:
    return " ".join(f"b{i} is on the table." for i in range(count))


def test_a_long_task_is_read_off_the_event_loop(client: httpx.Client, server_url: str) -> None:
    task = _distinct(4_400)  # about 100,000 characters
    assert 95_000 < len(task) <= MAX_TEXT

    def post() -> httpx.Response:
        with httpx.Client(base_url=server_url, timeout=120.0) as own:
            return own.post("/v1/plans", json={"domain": "blocksworld", "task": task})

    with ThreadPoolExecutor(max_workers=1) as pool:
        planning = pool.submit(post)
        time.sleep(0.3)  # the body is in
        slowest, polls = 0.0, 0
        while not planning.done():
            started = time.monotonic()
            assert client.get("/healthz").status_code == 200
            slowest = max(slowest, time.monotonic() - started)
            polls += 1
            time.sleep(0.05)
        response = planning.result()
    assert polls >= 3, "the plan request ended too soon to tell"
    assert slowest < 1.0, f"/healthz took {slowest:.2f} s while the task was read"
    # 4,400 blocks are more objects than an extraction may have: a clear failure, no plan.
    assert response.status_code == 200, response.text
    assert response.json()["fast"]["failure_reason"] == "extraction_error"


# --- in-process: the extractor's work grows linearly -------------------------------------------


@pytest.fixture(scope="module")
def library() -> DomainLibrary:
    return load_library(BUILTIN_DOMAINS_DIR, cache_dir=None)


def _calls(spec: DomainSpec, text: str) -> int:
    """How many Python function calls reading ``text`` makes."""
    count = 0

    def profile(frame: FrameType, event: str, arg: Any) -> None:
        nonlocal count
        if event == "call":
            count += 1

    sys.setprofile(profile)
    try:
        extract_with_rules(spec, text)
    finally:
        sys.setprofile(None)
    return count


SHAPES: dict[str, tuple[str, Callable[[int], str]]] = {
    "distinct": ("blocksworld", _distinct),
    "repeated": ("blocksworld", lambda n: " ".join(["b1 is on the table."] * n)),
    # Each sentence reads as two predicates (at-robby, at) until the types settle it.
    "ambiguous": ("grippers", lambda n: " ".join(f"robot{i} is in room{i}." for i in range(n))),
    # Each robot has two grippers: "the robots' grippers" pairs every robot with its own.
    "parts": ("grippers", lambda n: (
        f"You control {n} robots, each robot has a left gripper and a right gripper. "
        + " ".join(f"robot{i} is in room1." for i in range(1, n + 1))
        + " The robots' grippers are free.")),
}


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_the_extractor_does_work_linear_in_the_sentences(library: DomainLibrary,
                                                         shape: str) -> None:
    domain, make = SHAPES[shape]
    spec = library.get(domain)
    assert spec is not None
    extract_with_rules(spec, make(3))  # the glossary compiled: not the text's cost
    small, large = _calls(spec, make(50)), _calls(spec, make(400))
    # Eight times the sentences: a linear reader does at most eight times the work (plus
    # a little); the quadratic one did 16 to 55 times.
    assert large <= 8.5 * small, (shape, small, large)


def test_a_huge_count_names_no_objects(library: DomainLibrary) -> None:
    spec = library.get("tyreworld")
    assert spec is not None
    text = "There are 1000000 intact tyres. You have 2 intact tyres: r1 and r2."
    extract_with_rules(spec, "r1 is intact.")  # the glossary compiled: not the text's cost
    calls = _calls(spec, text)
    result = extract_with_rules(spec, text)
    assert calls < 100_000, calls  # naming a million tyres took millions
    assert any(d.code == "count_too_large" and str(MAX_COUNTED_OBJECTS) in d.message
               for d in result.diagnostics)
    assert {o.name for o in result.extraction.objects} == {"r1", "r2"}


def test_the_benchmark_prints_the_curve_for_both_shapes() -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "perf" / "extract_curve.py"), "--sizes", "1000", "2000",
         "--json"], cwd=ROOT, capture_output=True, text=True, timeout=120, check=True)
    points = [json.loads(line) for line in done.stdout.splitlines()]
    assert [(p["shape"], p["chars"] >= size) for p, size in
            zip(points, (1000, 2000, 1000, 2000), strict=True)] == [
        ("distinct", True), ("distinct", True), ("repeated", True), ("repeated", True)]
    assert all(p["seconds"] >= 0 and p["sentences"] > 0 for p in points)
    assert [p["objects"] for p in points][2:] == [1, 1]
