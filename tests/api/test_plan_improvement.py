"""Background plan improvement (issue 29) over real HTTP against a real ``duplex serve`` with real
Fast Downward, on SQLite and PostgreSQL: a job answered with lama-first's plan searches on and
replaces its plan with cheaper valid ones (version, plan revision, the ``plan_improved`` event,
the ``job.plan_improved`` webhook), is optimal only after a proof, stops when cancelled, offers
a ``proposed_plan`` instead once progress was reported (and takes it when accepted), and does
nothing more with ``quality: "first"``; an invalid or equal-cost plan changes nothing.

The tasks are blocksworld towers whose first plan is far from optimal (tests/support/blocks.py):
7 blocks, lama-first 24 steps, optimal 14 (proven in a fraction of a second); 14 blocks,
lama-first 66 steps, no proof in seconds."""

from __future__ import annotations

import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import httpx
import pytest
from conftest import Server
from support.api import backend_params, launch, new_database, sse_events, wait_up
from support.blocks import (
    DOMAIN,
    LARGE_FIRST_COST,
    LARGE_TASK,
    SMALL_FIRST_COST,
    SMALL_OPTIMAL_COST,
    SMALL_TASK,
)
from support.webhooks import Hooks, webhook_receiver

from app.config import BUILTIN_DOMAINS_DIR
from app.db import repo
from app.db.session import make_engine, make_sessionmaker
from app.pipeline.improve import ImproveContext, PrioritySlots, apply_step, load_target
from app.planning import load_library
from app.planning.downward.solve import Outcome, SolveResult
from app.planning.improve import PlanQuality, Step, StepKind, judge_step
from app.planning.validate import validate_texts


@pytest.fixture(scope="module")
def hooks() -> Iterator[Hooks]:
    with webhook_receiver() as receiver:
        yield receiver


@dataclass
class Served:
    server: Server
    database_url: str


@pytest.fixture(scope="module", params=backend_params())
def served(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[Served]:
    folder = tmp_path_factory.mktemp(f"improve-{request.param}")
    url = new_database(str(request.param), folder)
    # Two planner slots: an improvement holds one, a first plan the other (or preempts it).
    server = launch(folder, url, {"DUPLEX_WEBHOOK_ALLOW_PRIVATE": "true",
                                  "DUPLEX_PLANNER_CONCURRENCY": "2"})
    try:
        yield Served(wait_up(server), url)
    finally:
        server.stop()


@pytest.fixture(scope="module")
def client(served: Served) -> Iterator[httpx.Client]:
    with served.server.client() as http:
        yield http


def _plan(client: httpx.Client, task: str, **options: Any) -> dict[str, Any]:
    answer = client.post("/v1/plans", json={"domain": "blocksworld", "task": task,
                                            "options": options})
    job: dict[str, Any] = answer.raise_for_status().json()
    assert job["status"] == "succeeded", job
    assert job["plan_revision"] == 1 and job["optimal"] is False, job
    return job


def _job(client: httpx.Client, job_id: str) -> dict[str, Any]:
    body: dict[str, Any] = client.get(f"/v1/jobs/{job_id}").raise_for_status().json()
    return body


def _until(client: httpx.Client, job_id: str, done: Any, timeout_s: float = 90.0
           ) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    while True:
        job = _job(client, job_id)
        if done(job):
            return job
        assert time.monotonic() < deadline, job
        time.sleep(0.1)


def _ended(job: dict[str, Any]) -> bool:
    return job["improvement"] is not None and job["improvement"]["state"] != "running"


def _improvements(client: httpx.Client, job_id: str) -> list[dict[str, Any]]:
    items = client.get(f"/v1/jobs/{job_id}/attempts").raise_for_status().json()["items"]
    return [a for a in items if a["kind"] == "plan_improvement"]


def _problem(client: httpx.Client, job_id: str) -> str:
    items = client.get(f"/v1/jobs/{job_id}/attempts").raise_for_status().json()["items"]
    problem: str = items[0]["revision"]["pddl"]
    return problem


def test_improvements_replace_the_plan_grow_its_revision_and_are_announced(
        client: httpx.Client, hooks: Hooks) -> None:
    answer = _plan(client, SMALL_TASK, quality="improve", quality_budget_s=60,
                   webhook_url=hooks.url)
    assert answer["cost"] == SMALL_FIRST_COST
    job_id = answer["id"]
    # The stream stays open while the job improves, and ends when the improvement does.
    events = list(sse_events(client, f"/v1/jobs/{job_id}/events", timeout_s=90))
    assert events[-1].event == "end"
    improved = [e.data for e in events if e.event == "plan_improved"]
    costs = [d["cost"] for d in improved]
    assert costs and all(a > b for a, b in zip([SMALL_FIRST_COST, *costs], costs, strict=False))
    assert costs[-1] == SMALL_OPTIMAL_COST
    last = [e.data for e in events if e.event == "status"][-1]
    assert last["improvement"]["state"] == "optimal" and last["cost"] == SMALL_OPTIMAL_COST

    job = _job(client, job_id)
    assert job["cost"] == SMALL_OPTIMAL_COST and job["plan_revision"] == 1 + len(improved)
    assert job["version"] > answer["version"]
    assert len(job["plan"]) == SMALL_OPTIMAL_COST
    assert job["improvement"]["quality"] == "improve" and job["improvement"]["steps"] >= 3
    # The plans the job held, for the dashboard's chart: the first one, then each improvement.
    held = job["improvement"]["plans"]
    assert [p["cost"] for p in held] == [SMALL_FIRST_COST, *costs]
    assert [p["revision"] for p in held] == list(range(1, job["plan_revision"] + 1))
    assert [p["config"] for p in held] == [answer["planner_config"],
                                           *(d["config"] for d in improved)]
    assert held[0]["at"] == answer["finished_at"]
    assert [p["at"] for p in held] == sorted(p["at"] for p in held)
    etag = f'W/"{job_id}-{answer["version"]}"'
    assert client.get(f"/v1/jobs/{job_id}", headers={"If-None-Match": etag}).status_code == 200

    # Each improvement is an attempt; those that replaced the plan hold valid, cheaper plans.
    problem = _problem(client, job_id)
    attempts = _improvements(client, job_id)
    replaced = [a for a in attempts
                if any(d["code"] == "plan_improved" for d in a["diagnostics"])]
    assert [a["validation"]["cost"] for a in replaced] == costs
    for attempt in replaced:
        assert attempt["outcome"] == "succeeded"
        assert attempt["planner_output"]["config"].startswith(("lama-wastar-w", "astar-lmcut"))
        checked = validate_texts(DOMAIN, problem, attempt["plan"])
        assert checked.valid and checked.cost == attempt["validation"]["cost"]

    plan = client.get(f"/v1/jobs/{job_id}/plan")
    assert plan.status_code == 200
    assert plan.headers["x-duplex-plan-revision"] == str(job["plan_revision"])
    assert len(plan.json()["steps"]) == SMALL_OPTIMAL_COST

    body = hooks.wait_for("job.plan_improved", job_id, plan_cost=float(SMALL_OPTIMAL_COST))
    assert body["status"] == "succeeded" and len(body["plan"]) == SMALL_OPTIMAL_COST


def test_a_plan_is_optimal_only_after_a_proof(client: httpx.Client) -> None:
    # 7 blocks: A* with LM-cut proves the optimum within the budget.
    small = _plan(client, SMALL_TASK, quality="optimal", quality_budget_s=60)
    proven = _until(client, small["id"], _ended)
    assert proven["improvement"]["state"] == "optimal", proven["improvement"]
    assert proven["optimal"] is True and proven["lower_bound"] == proven["cost"] == SMALL_OPTIMAL_COST
    proofs = [a for a in _improvements(client, small["id"])
              if a["planner_output"]["config"] == "astar-lmcut"]
    assert proofs, "no optimal search ran"
    # Every plan put in place is listed, in order, whichever search found it.
    replaced = [a for a in _improvements(client, small["id"])
                if any(d["code"] == "plan_improved" for d in a["diagnostics"])]
    held = proven["improvement"]["plans"]
    assert [p["cost"] for p in held[1:]] == [float(a["planner_output"]["cost"]) for a in replaced], held
    assert held[-1]["cost"] == SMALL_OPTIMAL_COST, held

    # 14 blocks: no proof in 4 s; the plan is better, not optimal, with the bound reached.
    large = _plan(client, LARGE_TASK, quality="improve", quality_budget_s=4)
    assert large["cost"] == LARGE_FIRST_COST
    job = _until(client, large["id"], _ended)
    assert job["improvement"]["state"] == "finished", job["improvement"]
    assert job["optimal"] is False
    assert job["cost"] < LARGE_FIRST_COST
    assert job["lower_bound"] is not None and 0 < job["lower_bound"] < job["cost"]
    held = job["improvement"]["plans"]
    assert held[0]["cost"] == LARGE_FIRST_COST and held[-1]["cost"] == job["cost"]


def test_quality_first_answers_the_first_plan_and_does_nothing_more(client: httpx.Client) -> None:
    first = _plan(client, SMALL_TASK, quality="first")
    # A later job's improvement ends after this one's would have begun (one search at a time).
    later = _plan(client, SMALL_TASK, quality="improve", quality_budget_s=60)
    assert _until(client, later["id"], _ended)["cost"] == SMALL_OPTIMAL_COST
    job = _job(client, first["id"])
    assert job["version"] == first["version"] and job["improvement"] is None
    assert job["cost"] == SMALL_FIRST_COST and job["plan_revision"] == 1
    assert job["attempts"] == 1 and not _improvements(client, first["id"])


def test_cancel_stops_improving_and_progress_turns_improvements_into_proposals(
        client: httpx.Client, hooks: Hooks) -> None:
    # A long improvement holds the one improvement share this server runs.
    long = _plan(client, LARGE_TASK, quality="improve", quality_budget_s=120)
    _until(client, long["id"], lambda j: j["improvement"] is not None)
    # This job's improvement waits behind it; meanwhile a backend starts executing its plan.
    executed = _plan(client, SMALL_TASK, quality="improve", quality_budget_s=60,
                     webhook_url=hooks.url)
    report = client.post(f"/v1/jobs/{executed['id']}/progress", json={"step": 1, "status": "done"})
    assert report.status_code == 200, report.text
    assert report.json()["replanned"] is False

    cancelled = client.delete(f"/v1/jobs/{long['id']}")
    assert cancelled.status_code == 200, cancelled.text
    assert cancelled.json()["status"] == "succeeded" and cancelled.json()["cancel_requested"]
    stopped = _until(client, long["id"], _ended, timeout_s=15)
    assert stopped["improvement"]["state"] == "cancelled", stopped["improvement"]
    assert stopped["status"] == "succeeded" and stopped["plan"]
    count = len(_improvements(client, long["id"]))
    time.sleep(1.5)
    assert len(_improvements(client, long["id"])) == count
    assert client.get(f"/v1/jobs/{long['id']}/plan").status_code == 200

    job = _until(client, executed["id"], _ended)
    assert job["improvement"]["state"] == "optimal", job["improvement"]
    # The plan being executed stays; the cheaper one is offered, proven optimal.
    assert job["plan"] == executed["plan"] and job["plan_revision"] == 1
    assert job["cost"] == SMALL_FIRST_COST and job["optimal"] is False
    proposal = job["proposed_plan"]
    assert proposal is not None and proposal["revision"] == 1
    assert proposal["cost"] == SMALL_OPTIMAL_COST and proposal["optimal"] is True
    assert validate_texts(DOMAIN, _problem(client, executed["id"]), proposal["plan"]).valid
    assert job["lower_bound"] == SMALL_OPTIMAL_COST
    hooks.wait_for("job.plan_proposed", executed["id"])
    assert not [b for b in hooks.bodies
                if b["job_id"] == executed["id"] and b["event"] == "job.plan_improved"]

    stale = client.post(f"/v1/jobs/{executed['id']}/proposal", json={"revision": 2})
    assert stale.status_code == 409, stale.text
    accepted = client.post(f"/v1/jobs/{executed['id']}/proposal", json={"revision": 1})
    assert accepted.status_code == 200, accepted.text
    taken = accepted.json()
    assert taken["plan"] == proposal["plan"] and taken["plan_revision"] == 2
    assert taken["cost"] == SMALL_OPTIMAL_COST and taken["optimal"] is True
    assert taken["proposed_plan"] is None and taken["progress"] is None
    plan = client.get(f"/v1/jobs/{executed['id']}/plan")
    assert plan.headers["x-duplex-plan-revision"] == "2"
    assert client.post(f"/v1/jobs/{executed['id']}/proposal",
                       json={"revision": 2}).status_code == 409


async def test_an_invalid_or_equal_cost_plan_changes_nothing(client: httpx.Client,
                                                             served: Served) -> None:
    answer = _plan(client, SMALL_TASK, quality="first")
    engine = make_engine(served.database_url)
    try:
        library = load_library(BUILTIN_DOMAINS_DIR)
        ctx = ImproveContext(sessions=make_sessionmaker(engine), library=library,
                             planner_slots=PrioritySlots(1), memory_limit_mb=2048,
                             default_quality=PlanQuality.IMPROVE, default_budget_s=10,
                             max_budget_s=60)
        async with ctx.sessions() as session:
            stored = await repo.load_job(session, job_id=answer["id"])
        assert stored is not None
        loaded = await load_target(ctx, stored)
        assert loaded is not None
        target, spec = loaded
        plan = tuple(answer["plan"])
        # The planner's word is not taken: one plan skips a step, the other is the same plan.
        for steps, claimed in ((plan[1:], 1), (plan, SMALL_FIRST_COST - 5)):
            result = SolveResult(outcome=Outcome.SOLVED, plan=steps, cost=claimed,
                                 config="lama-wastar-w5", planner_time_s=0.1,
                                 translate_time_s=0.05, search_time_s=0.05, exit_code=0,
                                 message="solved by lama-wastar-w5", stdout="", stderr="")
            for step in (Step(StepKind.ANYTIME, 5), Step(StepKind.OPTIMAL)):
                judged = judge_step(spec.pddl_text, target.problem, step, bound=target.cost,
                                    result=result)
                after, stop = await apply_step(ctx, target, judged)
                assert stop is None and after == target
    finally:
        await engine.dispose()
    job = _job(client, answer["id"])
    for key in ("plan", "cost", "plan_revision", "version", "lower_bound", "optimal",
                "proposed_plan"):
        assert job[key] == answer[key], key
    attempts = _improvements(client, answer["id"])
    assert [a["failure_reason"] for a in attempts] == ["invalid_plan", "invalid_plan",
                                                      "no_progress", "no_progress"]
    assert all(a["outcome"] == "failed" and not a["diagnostics"] for a in attempts)


def test_a_job_the_slow_system_solved_is_improved_too(client: httpx.Client) -> None:
    # No planner time on the fast path: the slow system re-plans with its own budget.
    answer = client.post("/v1/plans", json={
        "domain": "blocksworld", "task": SMALL_TASK,
        "options": {"time_limit": 0.01, "wait": 60, "quality": "improve",
                    "quality_budget_s": 60}}).raise_for_status().json()
    assert answer["status"] == "succeeded" and answer["system"] == "slow", answer
    job = _until(client, answer["id"], _ended)
    assert job["improvement"]["state"] == "optimal", job["improvement"]
    assert job["cost"] == SMALL_OPTIMAL_COST and job["optimal"] is True
    kinds = [a["kind"] for a in client.get(f"/v1/jobs/{answer['id']}/attempts").json()["items"]]
    assert kinds[:2] == ["fast", "replan"] and set(kinds[2:]) == {"plan_improvement"}, kinds


def test_an_execution_replan_replaces_the_plan_and_stops_the_improvement(
        client: httpx.Client) -> None:
    answer = _plan(client, LARGE_TASK, quality="improve", quality_budget_s=60)
    assert answer["improvement"]["state"] == "running"
    # The robot fails at step 3: a plan from the state before it is another problem's plan.
    for _ in range(10):  # 409: an improvement changed the job while the report was taken
        report = client.post(f"/v1/jobs/{answer['id']}/progress",
                             json={"step": 3, "status": "failed"})
        if report.status_code != 409:
            break
    assert report.status_code == 200, report.text
    assert report.json()["job"]["progress"]["outcome"] == "replanned"
    job = _until(client, answer["id"], _ended, timeout_s=20)
    assert job["improvement"]["state"] == "stopped", job["improvement"]
    assert job["plan_revision"] >= 2 and job["proposed_plan"] is None
    replanned = [a for a in client.get(f"/v1/jobs/{answer['id']}/attempts").json()["items"]
                 if a["kind"] == "execution_replan"]
    assert len(replanned) == 1 and job["plan"] == replanned[0]["plan"]
    assert job["optimal"] is False and job["lower_bound"] is None


TELEPORT = """
  (:action teleport
    :parameters (?b ?from ?to)
    :precondition (and (arm-empty) (on ?b ?from) (clear ?b) (clear ?to))
    :effect (and (on ?b ?to) (clear ?from) (not (on ?b ?from)) (not (clear ?to)))))
"""


def test_an_improvement_searches_the_domain_version_its_job_was_planned_with(
        client: httpx.Client) -> None:
    """A newer version of the job's domain (here: one with a shortcut action) never reaches the
    plan of a job planned with the older one: its search stays on the job's version."""
    domain_id = f"own-blocks-{uuid.uuid4().hex[:6]}"
    folder = BUILTIN_DOMAINS_DIR / "blocksworld"
    yaml = ((folder / "domain.yaml").read_text(encoding="utf-8")
            .replace("id: blocksworld", f"id: {domain_id}")
            .replace("aliases: [blocksworld-4ops]\n", ""))
    added = client.post("/v1/domains", json={"pddl": DOMAIN, "yaml": yaml})
    assert added.status_code == 201, added.text
    # A long improvement holds the one share: the job's search starts after the update.
    long = _plan(client, LARGE_TASK, quality="improve", quality_budget_s=120)
    answer = client.post("/v1/plans", json={"domain": domain_id, "task": LARGE_TASK, "options": {
        "quality": "improve", "quality_budget_s": 6}}).raise_for_status().json()
    assert answer["status"] == "succeeded" and answer["domain_version"] == 1, answer
    shortcut = DOMAIN.rstrip().removesuffix(")") + TELEPORT
    actions = yaml.index("actions:\n") + len("actions:\n")
    yaml2 = (yaml[:actions] + "  teleport:\n    meaning: move a clear block onto another\n"
             '    template: "teleport {0} from {1} to {2}"\n' + yaml[actions:])
    updated = client.put(f"/v1/domains/{domain_id}", json={"pddl": shortcut, "yaml": yaml2})
    assert updated.status_code == 200 and updated.json()["version"] == 2, updated.text
    client.delete(f"/v1/jobs/{long['id']}").raise_for_status()

    job = _until(client, answer["id"], _ended)
    assert job["improvement"]["state"] == "finished", job["improvement"]
    assert job["cost"] < answer["cost"], job  # it searched, on version 1
    assert not any(step.startswith("(teleport") for step in job["plan"]), job["plan"]
    assert validate_texts(DOMAIN, _problem(client, answer["id"]), job["plan"]).valid
