"""Execution feedback (``POST /v1/jobs/{id}/progress``) over real HTTP against a real
``duplex serve`` with API keys (tenants are real), on SQLite and PostgreSQL: a contradicting
observation or a failed step replans from the observed state (checked with the validator on that
state), a matching one is only recorded, repeats change nothing, the 4xx cases, the webhook and
the event stream report the replan, and ``DuplexClient.report_progress``."""

from __future__ import annotations

import asyncio
import json
import re
import threading
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from conftest import ROOT
from support.api import (
    P02_TASK,
    UNREAD_GOAL_TASK,
    Keyed,
    assert_problem,
    backend_params,
    serve_keyed,
    sse_events,
)
from support.webhooks import Hooks, webhook_receiver

from app.client import AsyncDuplexClient, DuplexClient, DuplexError
from app.planning.export import structured_plan
from app.planning.model.pddl import parse_task
from app.planning.validate import validate_texts

DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text()


@pytest.fixture(scope="module")
def hooks() -> Iterator[Hooks]:
    with webhook_receiver() as receiver:
        yield receiver


@pytest.fixture(scope="module", params=backend_params())
def keyed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
          ) -> Iterator[Keyed]:
    yield from serve_keyed(request, tmp_path_factory, "progress",
                           {"DUPLEX_WEBHOOK_ALLOW_PRIVATE": "true"})


@pytest.fixture(scope="module")
def alpha(keyed: Keyed) -> Iterator[httpx.Client]:
    with keyed.client(keyed.alpha) as client:
        yield client


def _solved(client: httpx.Client, webhook_url: str | None = None) -> dict[str, Any]:
    """A blocksworld job the rules extractor reads and the fast path solves."""
    options = {"webhook_url": webhook_url} if webhook_url else {}
    job: dict[str, Any] = client.post("/v1/plans", json={
        "domain": "blocksworld", "task": P02_TASK, "options": options}).raise_for_status().json()
    assert job["status"] == "succeeded", job
    return job


def _problem(client: httpx.Client, job_id: str, seq: int = 1) -> str:
    attempts = client.get(f"/v1/jobs/{job_id}/attempts").raise_for_status().json()["items"]
    pddl: str = attempts[seq - 1]["revision"]["pddl"]
    return pddl


def _state_after(problem: str, plan: list[str], k: int) -> list[str]:
    return sorted(str(a) for a in structured_plan(parse_task(DOMAIN, problem), plan).state_at(k))


def _facts(state: list[str]) -> dict[str, Any]:
    """A state as the extraction format's init (the job's objects are not repeated)."""
    return {"init": [{"predicate": f[1:-1].split()[0], "args": f[1:-1].split()[1:]}
                     for f in state]}


def _from_state(problem: str, state: list[str]) -> str:
    """The job's problem with ``state`` as its initial state: the observed world."""
    return re.sub(r"\(:init.*?\)\s*\(:goal", "(:init " + " ".join(state) + ")\n(:goal", problem,
                  flags=re.S | re.I)


def _dropped(state: list[str]) -> list[str]:
    """The state with the block the arm holds fallen onto the table."""
    held = next(f for f in state if f.startswith("(holding "))
    block = held[len("(holding "):-1]
    return sorted({f for f in state if f != held} | {f"(on-table {block})", f"(clear {block})",
                                                      "(arm-empty)"})


def test_contradicting_observation_replans_from_the_observed_state(
        alpha: httpx.Client, hooks: Hooks) -> None:
    job = _solved(alpha, hooks.url)
    hooks.wait_for("job.finished", job["id"])
    problem = _problem(alpha, job["id"])
    expected = _state_after(problem, job["plan"], 1)
    observed = _dropped(expected)
    sent = {"step": 1, "status": "done", "observation": _facts(observed)}
    answer = alpha.post(f"/v1/jobs/{job['id']}/progress", json=sent).raise_for_status().json()

    assert answer["replanned"] is True and answer["repeated"] is False
    assert answer["attempt"] == 2
    held = next(f for f in expected if f.startswith("(holding "))
    assert answer["missing"] == [held]
    assert set(answer["unexpected"]) == set(observed) - set(expected)
    new = answer["job"]
    assert new["status"] == "succeeded" and new["plan"] and new["plan"] != job["plan"]
    assert new["version"] > job["version"] and new["attempts"] == 2
    assert new["progress"]["step"] == 1 and new["progress"]["replanned"] is True
    assert new["progress"]["outcome"] == "replanned"
    assert len(new["plan_words"]) == len(new["plan"]) and new["cost"] == len(new["plan"])
    # The new plan is valid from the observed state, by our validator on that state ...
    assert validate_texts(DOMAIN, _from_state(problem, observed), new["plan"]).valid
    # ... and was not valid from it as the old plan's remaining steps.
    assert not validate_texts(DOMAIN, _from_state(problem, observed), job["plan"][1:]).valid

    attempts = alpha.get(f"/v1/jobs/{job['id']}/attempts").raise_for_status().json()["items"]
    replan = attempts[1]
    assert replan["kind"] == "execution_replan" and replan["outcome"] == "succeeded"
    assert replan["plan"] == new["plan"]
    diverged = [d for d in replan["diagnostics"] if d["code"] == "execution_diverged"]
    assert diverged and held in diverged[0]["message"] and "(on-table" in diverged[0]["message"]
    init = {f"({' '.join([f['predicate'], *f['args']])})" for f in
            replan["checked_extraction"]["init"]}
    assert init == set(observed)
    stored = alpha.get(f"/v1/jobs/{job['id']}").raise_for_status().json()
    assert stored["plan"] == new["plan"] and stored["progress"] == new["progress"]
    # The job's structured plan is the new one, from the observed state.
    exported = alpha.get(f"/v1/jobs/{job['id']}/plan").raise_for_status().json()
    assert [s["pddl"] for s in exported["steps"]] == new["plan"]

    hook = hooks.wait_for("job.replanned", job["id"])
    assert hook["plan"] == new["plan"] and hook["progress"]["step"] == 1
    assert "report" not in hook["progress"]
    events = list(sse_events(alpha, f"/v1/jobs/{job['id']}/events"))
    assert [e.data["kind"] for e in events if e.event == "attempt"] == ["fast", "execution_replan"]
    status = next(e for e in events if e.event == "status")
    assert status.data["plan"] == new["plan"] and status.data["progress"]["replanned"] is True
    assert status.id == f"{job['id']}-v{new['version']}"

    # The same report again (a retry): answered, nothing replanned or bumped.
    again = alpha.post(f"/v1/jobs/{job['id']}/progress", json=sent).raise_for_status().json()
    assert again["repeated"] is True and again["replanned"] is False
    assert again["job"]["version"] == new["version"] and again["job"]["attempts"] == 2
    assert again["job"]["plan"] == new["plan"]


def test_failed_step_replans_from_the_state_before_it(alpha: httpx.Client) -> None:
    job = _solved(alpha)
    problem = _problem(alpha, job["id"])
    answer = alpha.post(f"/v1/jobs/{job['id']}/progress",
                        json={"step": 3, "status": "failed"}).raise_for_status().json()
    assert answer["replanned"] is True and answer["missing"] == [] and answer["unexpected"] == []
    new = answer["job"]
    assert new["status"] == "succeeded" and new["progress"]["status"] == "failed"
    before = _state_after(problem, job["plan"], 2)
    assert validate_texts(DOMAIN, _from_state(problem, before), new["plan"]).valid
    repeat = alpha.post(f"/v1/jobs/{job['id']}/progress", json={"step": 3, "status": "failed"})
    assert repeat.json()["repeated"] is True and repeat.json()["job"]["attempts"] == 2


def test_matching_observation_is_recorded_without_replan(alpha: httpx.Client) -> None:
    job = _solved(alpha)
    problem = _problem(alpha, job["id"])
    state = _state_after(problem, job["plan"], 1)
    answer = alpha.post(f"/v1/jobs/{job['id']}/progress", json={
        "step": 1, "status": "done", "observation": _facts(state)}).raise_for_status().json()
    assert answer["replanned"] is False and answer["repeated"] is False
    assert answer["missing"] == [] and answer["unexpected"] == [] and answer["attempt"] is None
    recorded = answer["job"]
    assert recorded["plan"] == job["plan"] and recorded["attempts"] == 1
    assert recorded["version"] == job["version"] + 1
    assert recorded["progress"]["step"] == 1 and recorded["progress"]["status"] == "done"
    assert recorded["progress"]["at"] and recorded["progress"]["replanned"] is False
    assert recorded["progress"]["outcome"] == "on_plan"
    assert recorded["progress"]["failure_reason"] is None
    plain = alpha.post(f"/v1/jobs/{job['id']}/progress", json={"step": 2, "status": "done"})
    assert plain.status_code == 200 and plain.json()["job"]["progress"]["step"] == 2
    assert plain.json()["job"]["attempts"] == 1
    assert plain.headers["ETag"] == f'W/"{job["id"]}-{job["version"] + 2}"'


def test_a_replan_that_finds_no_plan_keeps_the_plan_and_says_replan_failed(
        alpha: httpx.Client, hooks: Hooks) -> None:
    job = _solved(alpha, hooks.url)
    hooks.wait_for("job.finished", job["id"])
    # No arm-empty and nothing held: no action applies, and the goal does not hold.
    stuck = ["(clear b1)", "(clear b2)", "(clear b3)", "(on-table b1)", "(on-table b2)",
             "(on-table b3)"]
    answer = alpha.post(f"/v1/jobs/{job['id']}/progress", json={
        "step": 1, "status": "done", "observation": _facts(stuck)}).raise_for_status().json()
    assert answer["replanned"] is True and answer["attempt"] == 2
    kept = answer["job"]
    # The robot's plan is not taken away: the job stays succeeded with the last good plan.
    assert kept["status"] == "succeeded" and kept["plan"] == job["plan"]
    assert kept["cost"] == job["cost"] and kept["failure_reason"] is None
    assert kept["links"]["plan"] is not None and kept["version"] == job["version"] + 1
    progress = kept["progress"]
    assert progress["outcome"] == "replan_failed" and progress["replanned"] is True
    assert progress["failure_reason"] == "unsolvable"
    assert "after step 1" in progress["failure_message"]
    attempts = alpha.get(f"/v1/jobs/{job['id']}/attempts").raise_for_status().json()["items"]
    assert [a["kind"] for a in attempts] == ["fast", "execution_replan"]
    assert attempts[1]["outcome"] == "failed" and attempts[1]["failure_reason"] == "unsolvable"
    exported = alpha.get(f"/v1/jobs/{job['id']}/plan").raise_for_status().json()
    assert [s["pddl"] for s in exported["steps"]] == job["plan"]
    hook = hooks.wait_for("job.replan_failed", job["id"])
    assert hook["status"] == "succeeded" and hook["plan"] == job["plan"]
    assert hook["progress"]["failure_reason"] == "unsolvable"
    # The world changed back (the arm freed): a later report is taken against the kept plan.
    later = alpha.post(f"/v1/jobs/{job['id']}/progress", json={"step": 2, "status": "done"})
    assert later.status_code == 200, later.text
    assert later.json()["job"]["progress"]["outcome"] == "on_plan"
    assert later.json()["job"]["plan"] == job["plan"]


def _stuffed(extra_objects: list[dict[str, str]], init: list[dict[str, Any]] | None = None
             ) -> dict[str, Any]:
    return {"step": 1, "status": "done",
            "observation": {"objects": extra_objects, "init": init or []}}


@pytest.mark.parametrize(("body", "says"), [
    (_stuffed([{"name": "a b", "type": "block"}],
              [{"predicate": "on-table", "args": ["a b"]}]), "'a b' is not one name"),
    (_stuffed([{"name": "x)) (:goal (and))", "type": "block"}]), "is not one name"),
    (_stuffed([{"name": "q", "type": "dragon"}]), "'dragon' is not a type"),
    (_stuffed([{"name": f"x{i}", "type": "block"} for i in range(600)]), "the limit is"),
], ids=["spaced-name", "pddl-in-a-name", "unknown-type", "600-objects"])
def test_a_report_is_checked_as_an_extraction_before_anything_changes(
        alpha: httpx.Client, body: dict[str, Any], says: str) -> None:
    job = _solved(alpha)
    problem = assert_problem(alpha.post(f"/v1/jobs/{job['id']}/progress", json=body),
                             422, "invalid_progress")
    assert says in problem["detail"], problem
    unchanged = alpha.get(f"/v1/jobs/{job['id']}").raise_for_status().json()
    assert unchanged["status"] == "succeeded" and unchanged["plan"] == job["plan"]
    assert unchanged["version"] == job["version"] and unchanged["progress"] is None
    assert unchanged["attempts"] == 1
    # The job still takes a good report.
    fine = alpha.post(f"/v1/jobs/{job['id']}/progress", json={"step": 1, "status": "done"})
    assert fine.status_code == 200 and fine.json()["job"]["progress"]["outcome"] == "on_plan"


@pytest.mark.parametrize(("body", "status", "code", "says"), [
    ({"step": 0, "status": "done"}, 422, "validation_error", "step"),
    ({"step": 99, "status": "done"}, 422, "invalid_progress", "1..6"),
    ({"step": 1, "status": "maybe"}, 422, "validation_error", "status"),
    ({"step": 1, "status": "done", "observation": "b1 fell"}, 422, "invalid_progress", "not text"),
    ({"step": 1, "status": "done", "observation": {"init": [
        {"predicate": "levitating", "args": ["b1"]}]}}, 422, "invalid_progress", "levitating"),
    ({"step": 1, "status": "done", "observation": {"init": [
        {"predicate": "on", "args": ["b1"]}]}}, 422, "invalid_progress", "argument"),
    ({"step": 1, "status": "done", "observation": {"init": [
        {"predicate": "on-table", "args": ["b9"]}]}}, 422, "invalid_progress", "b9"),
])
def test_reports_that_do_not_fit_are_refused(alpha: httpx.Client, body: dict[str, Any],
                                             status: int, code: str, says: str) -> None:
    job = _solved(alpha)
    assert len(job["plan"]) == 6
    problem = assert_problem(alpha.post(f"/v1/jobs/{job['id']}/progress", json=body), status, code)
    assert says in json.dumps(problem)
    unchanged = alpha.get(f"/v1/jobs/{job['id']}").json()
    assert unchanged["version"] == job["version"] and unchanged["progress"] is None


def test_other_tenants_unknown_and_unfinished_jobs(keyed: Keyed, alpha: httpx.Client) -> None:
    job = _solved(alpha)
    with keyed.client(keyed.beta) as beta:
        assert_problem(beta.post(f"/v1/jobs/{job['id']}/progress",
                                 json={"step": 1, "status": "done"}), 404, "not_found")
    assert_problem(alpha.post("/v1/jobs/nope/progress", json={"step": 1, "status": "done"}),
                   404, "not_found")
    failed = alpha.post("/v1/plans", json={"domain": "blocksworld", "task": UNREAD_GOAL_TASK}).json()
    assert failed["status"] == "failed"
    refused = assert_problem(alpha.post(f"/v1/jobs/{failed['id']}/progress",
                                        json={"step": 1, "status": "done"}), 409, "conflict")
    assert refused["job_status"] == "failed"
    assert alpha.get(f"/v1/jobs/{job['id']}").json()["progress"] is None


def test_client_report_progress(keyed: Keyed, alpha: httpx.Client) -> None:
    job = _solved(alpha)
    problem = _problem(alpha, job["id"])
    observed = _dropped(_state_after(problem, job["plan"], 1))
    with DuplexClient(keyed.server.url, keyed.alpha) as client:
        done = client.report_progress(job["id"], 1)
        assert done["replanned"] is False and done["job"]["progress"]["step"] == 1
        replanned = client.report_progress(job["id"], 1, "done", observation=_facts(observed))
        assert replanned["replanned"] is True
        assert validate_texts(DOMAIN, _from_state(problem, observed),
                              replanned["job"]["plan"]).valid
        with pytest.raises(DuplexError) as refused:
            client.report_progress(job["id"], 99)
        assert refused.value.status == 422

    async def async_report() -> dict[str, Any]:
        async with AsyncDuplexClient(keyed.server.url, keyed.alpha) as client:
            return await client.report_progress(job["id"], 2, "failed")

    failed = asyncio.run(async_report())
    assert failed["replanned"] is True and failed["job"]["attempts"] == 3
    assert failed["job"]["progress"]["status"] == "failed"


def test_the_same_report_at_once_replans_once(alpha: httpx.Client) -> None:
    job = _solved(alpha)
    problem = _problem(alpha, job["id"])
    sent = {"step": 1, "status": "done",
            "observation": _facts(_dropped(_state_after(problem, job["plan"], 1)))}
    answers: list[httpx.Response] = []
    start = threading.Barrier(3)

    def report() -> None:
        start.wait()
        answers.append(alpha.post(f"/v1/jobs/{job['id']}/progress", json=sent))

    threads = [threading.Thread(target=report) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert [a.status_code for a in answers] == [200, 200, 200], [a.text for a in answers]
    bodies = [a.json() for a in answers]
    assert sum(b["replanned"] for b in bodies) == 1
    assert sum(b["repeated"] for b in bodies) == 2
    stored = alpha.get(f"/v1/jobs/{job['id']}").json()
    assert stored["attempts"] == 2 and stored["version"] == job["version"] + 1
    assert {b["job"]["plan"] == stored["plan"] for b in bodies} == {True}
