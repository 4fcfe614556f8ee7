"""Hostile and oversized inputs over real HTTP: each gets a clear error or a typed failure.

One real ``duplex serve`` (SQLite, the offline rule extractor, no slow model) with small limits
so the edges are cheap to reach: task texts up to 2,000 characters, bodies up to 1.2 MB, 64 MB
of memory for each planner component (enough for the small tasks here, not for a huge
grounding), a 5 s cap on a request's planner time. Two jobs are planned before anything hostile
is sent; the last test checks that they are still there, unchanged, and that the server answers.
The NUL-character test also runs on PostgreSQL (a server of its own) where one is available.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import BENCH, ROOT, Server
from support.api import (
    P02_PROBLEM,
    P02_TASK,
    UNREAD_GOAL_TASK,
    assert_problem,
    backend_params,
    launch,
    new_database,
    wait_final,
    wait_up,
)

from app.planning.model.names import SAFE_NAME
from app.planning.model.pddl import parse_task

MAX_TASK_CHARS = 2_000
MAX_BODY_BYTES = 1_200_000
PLANNER_MEMORY_MB = 64
MAX_PLANNER_S = 5
# The machine runs other suites at the same time: a planner bound of N s is asserted as N s plus
# this much for the request, the JSON and a busy scheduler.
SLACK_S = 15.0

BLOCKS_DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text()
BLOCKS_YAML = (ROOT / "domains" / "blocksworld" / "domain.yaml").read_text()
FLOORTILE = BENCH / "llmp" / "floortile"

# Each of these, pasted into PDDL as it is, would end a section early, open a new one, comment
# out the rest of a line, or break the text's structure.
EVIL_NAMES = (
    "b3) (:goal (and))",
    "b4 (:init (holding b1)) x",
    "; (:goal (and (on b1 b2)))",
    "b5\n)(:objects zz",
    "(and)",
    "define",
)


@dataclass(frozen=True)
class Stored:
    """A job planned before the hostile inputs, as it was then."""

    id: str
    status: str
    attempts: int
    plan: list[str] | None


@dataclass(frozen=True)
class Setup:
    server: Server
    stored: tuple[Stored, ...]


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Setup]:
    folder = tmp_path_factory.mktemp("hostile")
    env = {
        "DUPLEX_MAX_TASK_CHARS": str(MAX_TASK_CHARS),
        "DUPLEX_MAX_BODY_BYTES": str(MAX_BODY_BYTES),
        "DUPLEX_PLANNER_MEMORY_LIMIT_MB": str(PLANNER_MEMORY_MB),
        "DUPLEX_MAX_REQUEST_PLANNER_TIME_LIMIT_S": str(MAX_PLANNER_S),
        "DUPLEX_FAST_PLANNER_TIME_LIMIT_S": str(MAX_PLANNER_S),
        "DUPLEX_SLOW_PLANNER_TIME_LIMIT_S": str(MAX_PLANNER_S),
        "DUPLEX_RATE_LIMIT_PER_MINUTE": "100000",
    }
    server = wait_up(launch(folder, f"sqlite+aiosqlite:///{folder / 'duplex.db'}", env))
    try:
        stored = []
        with server.client() as client:
            for task in (P02_TASK, UNREAD_GOAL_TASK):
                response = client.post("/v1/plans", json={"domain": "blocksworld", "task": task})
                assert response.status_code in (200, 202), response.text
                job = wait_final(client, response.json()["id"])
                stored.append(Stored(job["id"], job["status"], job["attempts"], job["plan"]))
        assert {s.status for s in stored} == {"succeeded", "failed"}, stored
        yield Setup(server, tuple(stored))
    finally:
        server.stop()


@pytest.fixture
def client(setup: Setup) -> Iterator[httpx.Client]:
    with setup.server.client() as c:
        yield c


def _plan(client: httpx.Client, task: str, observation: Any = None, **options: Any
          ) -> httpx.Response:
    body: dict[str, Any] = {"domain": "blocksworld", "task": task, "options": options}
    if observation is not None:
        body["observation"] = observation
    return client.post("/v1/plans", json=body)


def _raw_post(client: httpx.Client, path: str, content: bytes | Iterator[bytes]) -> httpx.Response:
    return client.post(path, content=content, headers={"content-type": "application/json"})


def _attempts(client: httpx.Client, job_id: str) -> list[dict[str, Any]]:
    items: list[dict[str, Any]] = client.get(f"/v1/jobs/{job_id}/attempts").json()["items"]
    return items


def _blocks_observation(names: list[str]) -> dict[str, Any]:
    """Extraction-format facts: every named block on the table and clear, the arm empty."""
    return {"objects": [{"name": n} for n in names],
            "init": [{"predicate": "arm-empty", "args": []}]
            + [{"predicate": p, "args": [n]} for n in names for p in ("on-table", "clear")]}


def _blocks_problem(count: int) -> str:
    """A blocksworld problem with ``count`` blocks on the table: its grounding grows as count²."""
    blocks = " ".join(f"b{i}" for i in range(count))
    init = " ".join(f"(on-table b{i}) (clear b{i})" for i in range(count))
    return (f"(define (problem wide) (:domain blocksworld) (:objects {blocks})\n"
            f"(:init (arm-empty) {init})\n(:goal (and (on b0 b1))))")


# --- size limits ------------------------------------------------------------------------------


def test_task_text_over_the_limit_is_413_and_at_the_limit_is_planned(client: httpx.Client
                                                                      ) -> None:
    over = _plan(client, "b" * (MAX_TASK_CHARS + 1))
    body = assert_problem(over, 413, "payload_too_large")
    assert str(MAX_TASK_CHARS) in body["detail"]
    at = _plan(client, "b" * MAX_TASK_CHARS)
    # No slow model here: a failure nothing can repair is final at once.
    assert at.status_code == 200 and at.json()["status"] == "failed", at.text
    assert at.json()["fast"]["failure_reason"] == "invalid_extraction"


def test_a_body_over_the_limit_is_413_before_it_is_parsed(client: httpx.Client) -> None:
    # Not JSON at all: were it parsed, the answer would be a 400 or 422, not a 413.
    junk = b"{" * (MAX_BODY_BYTES + 1)
    declared = _raw_post(client, "/v1/plans", junk)
    assert str(MAX_BODY_BYTES) in assert_problem(declared, 413, "payload_too_large")["detail"]

    # Chunked, with no Content-Length to check up front: counted as the bytes arrive.
    def chunks() -> Iterator[bytes]:
        for _ in range(MAX_BODY_BYTES // 65_536 + 2):
            yield b"[" * 65_536

    streamed = _raw_post(client, "/v1/solve", chunks())
    assert_problem(streamed, 413, "payload_too_large")
    # Just under the limit, the same junk reaches the parser and is a plain bad request.
    under = _raw_post(client, "/v1/plans", b"{" * (MAX_BODY_BYTES - 1000))
    assert under.status_code in (400, 422), under.text
    assert client.get("/healthz").status_code == 200


def test_deeply_nested_json_is_a_4xx_and_the_server_stays_up(client: httpx.Client) -> None:
    def nested(levels: int) -> bytes:
        observation = "[" * levels + "]" * levels
        return (f'{{"domain": "blocksworld", "task": "stack the blocks", '
                f'"observation": {{"init": {observation}}}}}').encode()

    # Too deep for the JSON parser itself.
    too_deep = _raw_post(client, "/v1/plans", nested(10_000))
    assert "nested too deeply" in assert_problem(too_deep, 400, "invalid_body")["detail"]
    # Parses, but far deeper than any observation is: refused by the schema, not left to crash
    # the code that stores it (this was a 500).
    for levels in (100, 900):
        deep = _raw_post(client, "/v1/plans", nested(levels))
        problem = assert_problem(deep, 422, "validation_error")
        assert problem["errors"][0]["loc"][:2] == ["body", "observation"], problem
    # A realistic depth goes through to a typed failure (init items that are not facts).
    shallow = _raw_post(client, "/v1/plans", nested(5))
    assert shallow.status_code == 200 and shallow.json()["status"] == "failed", shallow.text
    assert shallow.json()["fast"]["failure_reason"] == "extraction_error"
    assert client.get("/healthz").status_code == 200


# --- names and text ---------------------------------------------------------------------------


def _observed_blocks(names: list[str]) -> dict[str, Any]:
    objects = [{"name": "b1"}, {"name": "b2"}] + [{"name": n} for n in names]
    init = [{"predicate": "arm-empty", "args": []}]
    for obj in objects:
        init += [{"predicate": "on-table", "args": [obj["name"]]},
                 {"predicate": "clear", "args": [obj["name"]]}]
    return {"objects": objects, "init": init}


def test_names_that_try_to_inject_pddl_are_refused_and_never_reach_the_problem(
        client: httpx.Client) -> None:
    task = "Your goal is to move the blocks. b2 should be on top of b1."
    glued_names = [n for n in EVIL_NAMES if n != "define"]
    response = _plan(client, task, _observed_blocks(list(EVIL_NAMES)))
    # Refused, not rewritten into names: with no slow model the job fails at once.
    assert response.status_code == 200, response.text
    job = response.json()
    assert job["status"] == "failed" and job["failure_reason"] == "invalid_extraction", job
    refused = [d for d in job["fast"]["diagnostics"] if d["code"] == "glued_object_name"]
    assert sorted(d["subject"][0] for d in refused) == sorted(glued_names), refused
    (attempt,) = _attempts(client, job["id"])
    assert attempt["revision"] is None  # nothing was mapped, so nothing reached any PDDL


def test_reserved_words_as_names_are_rewritten_and_never_reach_the_problem(
        client: httpx.Client) -> None:
    task = "Your goal is to move the blocks. b2 should be on top of b1."
    response = _plan(client, task, _observed_blocks(["define", "and", "not"]))
    assert response.status_code == 200, response.text
    job = response.json()
    assert job["status"] == "succeeded" and job["plan"] == ["(pickup b2)", "(stack b2 b1)"]
    rewritten = [d for d in job["fast"]["diagnostics"] if d["code"] == "name_rewritten"]
    assert len(rewritten) == 3, rewritten  # once per name, not once per fact
    (attempt,) = _attempts(client, job["id"])
    pddl = attempt["revision"]["pddl"]
    for marker in ("(:goal", "(:init", "(:objects", "(define"):
        assert pddl.count(marker) == 1, pddl
    parsed = parse_task(BLOCKS_DOMAIN, pddl)
    names = set(parsed.problem.objects)
    assert len(names) == 5 and all(SAFE_NAME.match(n) for n in names), names
    assert [str(g) for g in parsed.problem.goal or ()] == ["(on b2 b1)"], parsed.problem.goal


def test_unicode_task_text_and_names(client: httpx.Client) -> None:
    task = "Stapelt die Blöcke 積み木 🧱 — b1 ist auf dem Tisch. Ünïcödé ohne Ziel."
    response = _plan(client, task)
    assert response.status_code == 200 and response.json()["status"] == "failed", response.text
    job = response.json()
    assert job["fast"]["failure_reason"] == "invalid_extraction"
    assert client.get(f"/v1/jobs/{job['id']}").json()["task"] == task  # stored as sent

    # The rule extractor reads goals about ASCII names only; the unicode names come in the
    # observation, which is where a robot's perception would put them.
    names = ["Blöck-Ä", "積み木", "ブロック", "b1", "b2"]
    planned = _plan(client, "Your goal is to move the blocks. b2 should be on top of b1.",
                    _blocks_observation(names))
    assert planned.status_code == 200, planned.text
    assert planned.json()["plan"] == ["(pickup b2)", "(stack b2 b1)"], planned.text
    pddl = _attempts(client, planned.json()["id"])[0]["revision"]["pddl"]
    assert pddl.isascii(), pddl
    objects = set(parse_task(BLOCKS_DOMAIN, pddl).problem.objects)
    # Names with no ASCII letter at all still get distinct safe names.
    assert len(objects) == len(names) and {"b1", "b2", "block-a"} <= objects, objects


def test_a_task_with_no_goal_is_a_typed_invalid_extraction(client: httpx.Client) -> None:
    response = _plan(client, "You have 2 blocks. b1 is on the table. b2 is on top of b1. "
                             "b2 is clear. Your arm is empty.")
    assert response.status_code == 200, response.text
    job = response.json()
    assert job["status"] == "failed" and job["failure_reason"] == "invalid_extraction", job
    fast = _attempts(client, job["id"])[0]
    assert fast["failure_reason"] == "invalid_extraction", fast
    assert "goal" in (fast["failure_message"] or ""), fast


@pytest.fixture(params=backend_params())
def any_backend(request: pytest.FixtureRequest, setup: Setup,
                tmp_path: Path) -> Iterator[httpx.Client]:
    """A client of the module's SQLite server, or of a fresh one on PostgreSQL."""
    if request.param == "sqlite":
        with setup.server.client() as c:
            yield c
        return
    server = wait_up(launch(tmp_path, new_database("postgres", tmp_path)))
    try:
        with server.client() as c:
            yield c
    finally:
        server.stop()


def test_nul_characters_are_a_422_on_every_backend(any_backend: httpx.Client) -> None:
    # PostgreSQL stores no U+0000 in text or JSON: bodies are refused by the schema, ids and
    # filters by the error mapping (these were 500s on PostgreSQL).
    client = any_backend
    for body in ({"domain": "blocksworld", "task": "b1 is on the table\x00"},
                 {"domain": "blocksworld", "task": "x", "observation": {"k\x00": 1}},
                 {"domain": "blocksworld", "task": "x",
                  "observation": {"objects": [{"name": "b\x001"}]}}):
        problem = assert_problem(client.post("/v1/plans", json=body), 422, "validation_error")
        assert "NUL" in problem["errors"][0]["msg"], problem
    upload = {"pddl": BLOCKS_DOMAIN + "\n; \x00\n",
              "yaml": BLOCKS_YAML.replace("id: blocksworld", "id: nul-bw", 1)}
    problem = assert_problem(client.post("/v1/domains", json=upload), 422, "validation_error")
    assert "NUL" in problem["errors"][0]["msg"], problem
    # SQLite stores and compares NUL like any character: nothing matches (404, an empty list).
    for method, path, found in (("GET", "/v1/jobs/%00", 404), ("GET", "/v1/jobs/%00/attempts", 404),
                                ("GET", "/v1/jobs/%00/events", 404), ("DELETE", "/v1/jobs/%00", 404),
                                ("GET", "/v1/domains/%00", 404), ("GET", "/v1/jobs?domain=%00", 200)):
        response = client.request(method, path)
        assert response.status_code in (found, 422), (path, response.text)
        if response.status_code == 422:
            assert_problem(response, 422, "invalid_character")
        elif found == 200:
            assert response.json()["items"] == []
    extras: tuple[tuple[str, dict[str, Any]], ...] = (("/v1/solve", {}),
                                                      ("/v1/validate", {"plan": []}))
    for path, extra in extras:
        response = client.post(path, json={"domain": "b\x00", "problem_pddl": P02_PROBLEM,
                                           **extra})
        problem = assert_problem(response, 422, "validation_error")
        assert "NUL" in problem["errors"][0]["msg"], problem
    assert client.get("/healthz").status_code == 200


# --- domains and PDDL -------------------------------------------------------------------------


def test_a_domain_upload_that_is_not_pddl_is_a_422_problem(client: httpx.Client) -> None:
    yaml = BLOCKS_YAML.replace("id: blocksworld", "id: hostile-bw", 1)
    for pddl in ("hello, this is not PDDL", "(" * 100_000, "(define (domain x) (:action"):
        response = client.post("/v1/domains", json={"pddl": pddl, "yaml": yaml})
        assert_problem(response, 422, "pddl_parse_error")
    for bad_yaml in ("{{{: - [", "- just\n- a list", "id: [unclosed"):
        response = client.post("/v1/domains", json={"pddl": BLOCKS_DOMAIN, "yaml": bad_yaml})
        assert_problem(response, 422, "invalid_domain")
    assert client.get("/v1/domains/hostile-bw").status_code == 404


def test_a_megabyte_of_pddl_gets_an_answer_within_its_bounds(client: httpx.Client) -> None:
    # Solvable: the benchmark problem padded with a megabyte of comments.
    padding = "; a comment line the parser skips\n" * 29_300
    padded = padding + P02_PROBLEM
    assert 990_000 < len(padded) <= 1_000_000
    assert len(json.dumps({"problem_pddl": padded}).encode()) < MAX_BODY_BYTES  # not a 413
    started = time.monotonic()
    solved = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": padded,
                                            "time_limit": MAX_PLANNER_S})
    assert solved.status_code == 200, solved.text
    assert solved.json()["status"] == "solved" and solved.json()["plan"], solved.text
    assert time.monotonic() - started < MAX_PLANNER_S + SLACK_S

    # A megabyte of real facts: its grounding does not fit the limits, which the answer says.
    wide = _blocks_problem(25_000)
    assert 900_000 < len(wide) <= 1_000_000
    started = time.monotonic()
    hard = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": wide,
                                          "time_limit": MAX_PLANNER_S})
    elapsed = time.monotonic() - started
    assert hard.status_code == 200, hard.text
    assert hard.json()["status"] in ("memout", "timeout"), hard.text
    assert hard.json()["message"], hard.text
    assert elapsed < MAX_PLANNER_S + SLACK_S, elapsed

    # One character over the schema's limit.
    over = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": "x" * 1_000_001})
    assert over.status_code in (413, 422), over.text
    assert_problem(over, over.status_code)


def test_a_planner_timeout_is_a_clear_status(client: httpx.Client) -> None:
    # The floortile ground truth p10: lama-first finds no plan in 15 s.
    body = {"domain_pddl": (FLOORTILE / "domain.pddl").read_text(),
            "problem_pddl": (FLOORTILE / "p10.pddl").read_text(), "time_limit": 1}
    started = time.monotonic()
    response = client.post("/v1/solve", json=body)
    assert response.status_code == 200, response.text
    result = response.json()
    assert result["status"] == "timeout" and result["plan"] == [], result
    assert "time limit" in result["message"], result
    assert result["planner_time_s"] < 1 + 2.0, result
    assert time.monotonic() - started < 1 + SLACK_S


def test_planner_timeout_on_the_fast_path_is_a_typed_failure(client: httpx.Client) -> None:
    names = [f"b{i}" for i in range(100)]
    response = _plan(client, "Your goal is to move the blocks. b2 should be on top of b1.",
                     _blocks_observation(names), time_limit=0.2)
    assert response.status_code == 202, response.text
    fast = response.json()["fast"]
    assert fast["failure_reason"] == "planner_timeout", fast
    assert fast["timings"]["planner_s"] < 0.2 + 1.0, fast
    client.delete(f"/v1/jobs/{response.json()['id']}")  # no need for the slow system's re-plan


def test_the_fast_path_answers_within_its_planner_budget(client: httpx.Client) -> None:
    # Nearly the extraction's object limit (500), from the observation: grounding the
    # 160,000 stack actions alone takes longer than the request's planner budget.
    names = [f"b{i}" for i in range(400)]
    limit = 0.5
    started = time.monotonic()
    response = _plan(client, "Your goal is to move the blocks. b2 should be on top of b1.",
                     _blocks_observation(names), time_limit=limit)
    elapsed = time.monotonic() - started
    client.delete(f"/v1/jobs/{response.json()['id']}")
    # Out of time or (the module's small memory limit) out of memory: either way the budget.
    # A timeout goes to the slow system's re-plan (202); a memout has no repair without a slow
    # model (the same memory limit there), so the job ends at once (200, failed).
    reason = response.json()["fast"]["failure_reason"]
    expected = {"planner_timeout": 202, "planner_memout": 200}
    assert reason in expected, response.text[:500]
    assert response.status_code == expected[reason], response.text[:500]
    # The budget, plus checking and mapping 800 facts, plus a busy machine.
    assert elapsed < limit + 5.0, elapsed


def test_a_planner_memout_is_a_clear_status(client: httpx.Client) -> None:
    started = time.monotonic()
    response = client.post("/v1/solve", json={"domain": "blocksworld",
                                              "problem_pddl": _blocks_problem(2_000),
                                              "time_limit": MAX_PLANNER_S})
    assert response.status_code == 200, response.text
    result = response.json()
    assert result["status"] == "memout", result
    assert f"{PLANNER_MEMORY_MB} MB" in result["message"], result
    assert time.monotonic() - started < MAX_PLANNER_S + SLACK_S


# --- afterwards -------------------------------------------------------------------------------


@pytest.mark.parametrize("url", [
    "http://127.0.0.1:8000/hook", "http://2130706433/hook", "http://0x7f000001/hook",
    "http://127.1/hook", "http://user:pw@127.0.0.1/hook", "http://169.254.169.254/latest/",
    "http://10.1.2.3/hook", "http://[fd00::1]/hook", "http://[::ffff:127.0.0.1]/hook",
])
def test_a_webhook_url_into_the_servers_network_is_a_422(client: httpx.Client, url: str
                                                         ) -> None:
    # The hostile test's webhook URLs (issue 16): the rest is in test_webhook_ssrf.py.
    body = assert_problem(_plan(client, P02_TASK, webhook_url=url), 422, "validation_error")
    assert body["errors"][0]["loc"][-1] == "webhook_url", body


def test_afterwards_the_server_answers_and_nothing_stored_is_lost(setup: Setup,
                                                                  client: httpx.Client) -> None:
    # Last in the file: runs after every hostile input above.
    assert setup.server.process.poll() is None, setup.server.log.read_text()[-3000:]
    assert client.get("/healthz").json()["status"] == "ok"
    assert client.get("/readyz").status_code == 200
    for before in setup.stored:
        now = client.get(f"/v1/jobs/{before.id}").json()
        assert (now["status"], now["attempts"], now["plan"]) == (
            before.status, before.attempts, before.plan), now
        assert len(_attempts(client, before.id)) == before.attempts
    # The server log holds no traceback: nothing above reached the 500 handler.
    log = setup.server.log.read_text(errors="replace")
    assert "Traceback" not in log, re.findall(r".{0,300}Traceback.{0,600}", log, re.S)[:1]

