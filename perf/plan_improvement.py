"""Measure background plan improvement (issue 29): the plan a job holds after its improvement
budget against the optimum, and first-plan latency with improvement on and off.

Starts the real service (SQLite, in-process worker, two planner slots) and the scripted fake LLM
(tests/fakes/fake_llm.py) answering each task text with its ground-truth extraction, so the job's
problem is the suite's own task. Two parts:

1. Quality: each task of ``--tasks`` posted alone with ``quality: "improve"`` and
   ``quality_budget_s`` = ``--budget``; once its improvement ends, the job's cost, proof and
   lower bound, against seq-opt-lmcut run directly for ``--optimal-budget`` seconds on the
   suite's domain (the optimum when it proves one). Every plan counted is validated by the
   service, and the job's final plan again here on the suite's domain.
2. Latency: the blocksworld and grippers tasks posted by ``--concurrency`` clients, rounds with
   ``quality: "first"`` and ``"improve"`` in pairs, each pair starting with the other mode: p50
   and p95 of the POST /v1/plans answer time, and how many improvement steps ran during the
   improve rounds. In the improve rounds every answered job starts an
   improvement that keeps running behind the next requests (one search at a time per process,
   taking a planner slot only when no first plan waits for one); the service is drained
   between pairs.
3. Burst (``--burst``): the same tasks as one burst of ``quality: "first"`` requests from
   ``--concurrency`` clients, in pairs: on an idle service, and while improvement steps run
   (barman p01's improvement, which no proof ends, started 2 s before the burst and cancelled
   after it): p50 and p95 of the answers, and the improvement steps that ran meanwhile.

    python perf/plan_improvement.py [--budget 10] [--optimal-budget 60] [--rounds 2] [--burst]
        [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import httpx

PERF = Path(__file__).resolve().parent
ROOT = PERF.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(PERF))

from load import Item, Processes, domains_subset, start_fake_llm, start_service  # noqa: E402
from plan_quality import TASKS  # noqa: E402

from app.benchmark.suite import load_suite  # noqa: E402
from app.benchmark.systems import ground_truth_text  # noqa: E402
from app.planning.downward.portfolio import solve_with  # noqa: E402
from app.planning.downward.solve import Outcome, SolverLimits  # noqa: E402
from app.planning.model.extraction import Extraction  # noqa: E402
from app.planning.model.pddl import parse_task  # noqa: E402
from app.planning.quality import DEFAULT_OPTIMAL_CONFIG  # noqa: E402
from app.planning.validate.validator import validate_texts  # noqa: E402

BENCH = ROOT.parent / "shared" / "bench"
LATENCY_SUITES = ("llmp/blocksworld", "llmp/grippers")
MEMORY_MB = 4096


@dataclass(frozen=True)
class Task:
    name: str
    item: Item
    domain_text: str
    """The suite's own domain (the job plans with the built-in one of the same id)."""


@dataclass(frozen=True)
class QualityRow:
    task: str
    first_cost: float | None
    final_cost: float | None
    optimal_cost: int | None
    """seq-opt-lmcut's, when it proved one within the optimal budget."""
    proven: bool
    lower_bound: float | None
    improvements: int
    """Plans that replaced the job's plan."""
    to_best_s: float | None
    """From the job's creation to the attempt that found its final plan."""
    state: str
    valid_on_suite: bool


def _task(name: str) -> Task:
    folder, task_id = name.split(":")
    suite = load_suite(BENCH / folder)
    task = next(t for t in suite.tasks if t.id == task_id)
    problem = ground_truth_text(suite, task)
    parsed = parse_task(suite.domain_text, problem)
    extraction = Extraction.from_problem(parsed.problem).to_json()
    text = (BENCH / folder / f"{task_id}.nl").read_text(encoding="utf-8").strip()
    item = Item(Path(folder).name, name, problem, text, extraction)
    return Task(name, item, suite.domain_text)


def _optimum(task: Task, budget_s: float) -> int | None:
    result = solve_with(task.domain_text, task.item.problem_pddl, config=DEFAULT_OPTIMAL_CONFIG,
                        limits=SolverLimits(time_limit_s=budget_s, memory_limit_mb=MEMORY_MB))
    if result.outcome is not Outcome.SOLVED:
        return None
    verdict = validate_texts(task.domain_text, task.item.problem_pddl, list(result.plan))
    return verdict.cost if verdict.valid else None


def _post(client: httpx.Client, item: Item, **options: Any) -> tuple[dict[str, Any], float]:
    started = time.perf_counter()
    answer = client.post("/v1/plans", json={"domain": item.domain_id, "task": item.task,
                                            "options": options})
    elapsed = time.perf_counter() - started
    return answer.json(), elapsed


def _until_ended(client: httpx.Client, answer: dict[str, Any], timeout_s: float
                 ) -> dict[str, Any]:
    """The job once its improvement ended (the answer itself when none started)."""
    if answer.get("improvement") is None:
        return answer
    deadline = time.monotonic() + timeout_s
    while True:
        job: dict[str, Any] = client.get(f"/v1/jobs/{answer['id']}").json()
        if job["improvement"]["state"] != "running" or time.monotonic() > deadline:
            return job
        time.sleep(0.2)


def _time_to_best(client: httpx.Client, job: dict[str, Any]) -> tuple[int, float | None]:
    items = client.get(f"/v1/jobs/{job['id']}/attempts").json()["items"]
    replaced = [a for a in items if any(d["code"] == "plan_improved" for d in a["diagnostics"])]
    if not replaced:
        return 0, None
    created = _seconds(job["created_at"])
    return len(replaced), round(_seconds(replaced[-1]["finished_at"]) - created, 2)


def _seconds(stamp: str) -> float:
    from datetime import datetime

    return datetime.fromisoformat(stamp).timestamp()


def quality_rows(client: httpx.Client, tasks: Sequence[Task], budget_s: float,
                 optimal_budget_s: float) -> list[QualityRow]:
    rows = []
    for task in tasks:
        optimum = _optimum(task, optimal_budget_s)
        answer, _ = _post(client, task.item, quality="improve", quality_budget_s=budget_s)
        if answer.get("status") != "succeeded":
            rows.append(QualityRow(task.name, None, None, optimum, False, None, 0, None,
                                   f"job {answer.get('status')}: {answer.get('failure_reason')}",
                                   False))
            continue
        job = _until_ended(client, answer, budget_s + 30)
        count, to_best = _time_to_best(client, job)
        valid = validate_texts(task.domain_text, task.item.problem_pddl, job["plan"]).valid
        rows.append(QualityRow(task.name, answer["cost"], job["cost"], optimum, job["optimal"],
                               job["lower_bound"], count, to_best,
                               (job["improvement"] or {}).get("state", "none"), valid))
    return rows


def _latency_items() -> list[Item]:
    items = []
    for folder in LATENCY_SUITES:
        suite = load_suite(BENCH / folder)
        for task in suite.tasks:
            problem = ground_truth_text(suite, task)
            facts = Extraction.from_problem(parse_task(suite.domain_text, problem).problem)
            if facts.goal_holds_initially():
                continue  # answered with the empty plan, no planner run to compete with
            text = (BENCH / folder / f"{task.id}.nl").read_text(encoding="utf-8").strip()
            items.append(Item(Path(folder).name, f"{folder}:{task.id}", problem, text,
                              facts.to_json()))
    return items


def _distinct(items: Sequence[Item]) -> list[Item]:
    """The items, each text once: the fake LLM answers the first rule whose text a request's
    contains, so no text may contain another's (raises ValueError)."""
    unique = list({item.task: item for item in items}.values())
    for a in unique:
        for b in unique:
            if a is not b and a.task in b.task:
                raise ValueError(f"task {a.name} is part of {b.name}")
    return unique


def _round(url: str, items: Sequence[Item], quality: str, concurrency: int
           ) -> tuple[list[float], list[str]]:
    """The answer times of the round's succeeded jobs, and their ids."""
    def client_run(offset: int) -> list[tuple[float, str]]:
        times = []
        with httpx.Client(base_url=url, timeout=120) as client:
            for item in items[offset::concurrency]:
                answer, elapsed = _post(client, item, quality=quality, quality_budget_s=10)
                if answer.get("status") == "succeeded":
                    times.append((elapsed, str(answer["id"])))
        return times

    with ThreadPoolExecutor(concurrency) as pool:
        done = [t for part in pool.map(client_run, range(concurrency)) for t in part]
    return [t for t, _ in done], [j for _, j in done]


def _steps_before(client: httpx.Client, job_ids: Sequence[str], until: float) -> int:
    """Improvement attempts of these jobs that ended before ``until`` (a wall-clock time)."""
    count = 0
    for job_id in job_ids:
        for attempt in client.get(f"/v1/jobs/{job_id}/attempts").json()["items"]:
            if attempt["kind"] == "plan_improvement" and _seconds(attempt["finished_at"]) < until:
                count += 1
    return count


def _drain(client: httpx.Client, timeout_s: float = 600) -> None:
    """Wait until no job of the service is improving."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        page = client.get("/v1/jobs", params={"limit": 200}).json()["items"]
        if not any((j.get("improvement") or {}).get("state") == "running" for j in page):
            return
        time.sleep(0.5)


def latency(url: str, client: httpx.Client, rounds: int, concurrency: int) -> dict[str, Any]:
    items = _latency_items()
    found: dict[str, list[float]] = {"first": [], "improve": []}
    during = 0
    for pair in range(rounds):
        # Each pair in turn starts with the other: no mode always runs first after a drain.
        for quality in ("first", "improve") if pair % 2 == 0 else ("improve", "first"):
            times, ids = _round(url, items, quality, concurrency)
            found[quality] += times
            if quality == "improve":
                during += _steps_before(client, ids, time.time())
        _drain(client)

    return {"tasks": len(items), "concurrency": concurrency, "rounds": rounds,
            "improvement_steps_during_improve_rounds": during,
            "first": _summary(found["first"]), "improve": _summary(found["improve"])}


BURST_BACKGROUND = "llmp/barman:p01"
"""A task whose improvement runs its whole budget (LM-cut proves nothing in a minute)."""


def _summary(values: list[float]) -> dict[str, Any]:
    ordered = sorted(values)
    return {"n": len(values), "p50_ms": round(statistics.median(ordered) * 1000, 1),
            "p95_ms": round(ordered[int(0.95 * (len(ordered) - 1))] * 1000, 1)}


def burst(url: str, client: httpx.Client, background: Item, rounds: int, concurrency: int
          ) -> dict[str, Any]:
    """Bursts of first plans on an idle service and while an improvement's steps run."""
    items = _latency_items()
    found: dict[str, list[float]] = {"idle": [], "improving": []}
    steps = 0
    for pair in range(rounds):
        for mode in ("idle", "improving") if pair % 2 == 0 else ("improving", "idle"):
            job_id = None
            if mode == "improving":
                answer, _ = _post(client, background, quality="improve", quality_budget_s=120)
                assert answer.get("status") == "succeeded", answer
                job_id = str(answer["id"])
                time.sleep(2.0)  # past the quiet time: its first step is running
            started = time.time()
            times, _ = _round(url, items, "first", concurrency)
            found[mode] += times
            if job_id is not None:
                steps += _steps_between(client, job_id, started, time.time())
                client.delete(f"/v1/jobs/{job_id}")
            _drain(client)
    return {"tasks": len(items), "concurrency": concurrency, "rounds": rounds,
            "improvement_steps_ended_during_bursts": steps,
            "idle": _summary(found["idle"]), "improving": _summary(found["improving"])}


def _steps_between(client: httpx.Client, job_id: str, since: float, until: float) -> int:
    """The job's improvement attempts that ended between two wall-clock times."""
    items = client.get(f"/v1/jobs/{job_id}/attempts").json()["items"]
    return sum(1 for a in items if a["kind"] == "plan_improvement"
               and since <= _seconds(a["finished_at"]) <= until)


def _table(rows: Sequence[QualityRow]) -> str:
    lines = ["| task | first plan | after the budget | optimum (LM-cut) | ratio | proven, lower "
             "bound | replacements, s to best | state |", "|---|---:|---:|---:|---:|---|---|---|"]
    for r in rows:
        ratio = (f"{r.final_cost / r.optimal_cost:.2f}" if r.final_cost is not None
                 and r.optimal_cost else "—")
        lines.append(f"| {r.task} | {r.first_cost} | {r.final_cost} | "
                     f"{r.optimal_cost if r.optimal_cost is not None else 'not proven'} | "
                     f"{ratio} | {'yes' if r.proven else 'no'}, {r.lower_bound} | "
                     f"{r.improvements}, {r.to_best_s} | {r.state} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", nargs="*", default=list(TASKS))
    parser.add_argument("--budget", type=float, default=10.0)
    parser.add_argument("--optimal-budget", type=float, default=60.0)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--concurrency", type=int, default=2)
    parser.add_argument("--skip-latency", action="store_true")
    parser.add_argument("--skip-quality", action="store_true")
    parser.add_argument("--burst", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    tasks = [] if args.skip_quality else [_task(name) for name in args.tasks]
    latency_items = [] if args.skip_latency and not args.burst else _latency_items()
    background = _task(BURST_BACKGROUND).item
    extra = [background] if args.burst and all(t.name != BURST_BACKGROUND for t in tasks) else []
    procs = Processes()
    with tempfile.TemporaryDirectory(prefix="plan-improvement-") as tmp_name:
        tmp = Path(tmp_name)
        try:
            llm = start_fake_llm(tmp, _distinct([t.item for t in tasks] + latency_items + extra),
                                 0.0, procs)
            domains = sorted({t.item.domain_id for t in tasks} | {"blocksworld", "grippers"}
                             | {i.domain_id for i in extra})
            env = {"DATABASE_URL": f"sqlite+aiosqlite:///{tmp / 'duplex.db'}",
                   "DUPLEX_DOMAINS_DIR": str(domains_subset(tmp, domains)),
                   "DUPLEX_FAST_LLM_BASE_URL": llm, "DUPLEX_FAST_LLM_MODEL": "fake",
                   "DUPLEX_PLANNER_CONCURRENCY": "2", "DUPLEX_RATE_LIMIT_PER_MINUTE": "1000000",
                   "DUPLEX_PLAN_QUALITY": "improve"}
            import os

            full_env = {k: v for k, v in os.environ.items()
                        if k not in ("REDIS_URL", "DUPLEX_SLOW_LLM_BASE_URL")} | env
            url, _ = start_service(tmp, full_env, 0, procs)
            with httpx.Client(base_url=url, timeout=120) as client:
                rows = quality_rows(client, tasks, args.budget, args.optimal_budget)
                timing = (None if args.skip_latency
                          else latency(url, client, args.rounds, args.concurrency))
                bursts = (burst(url, client, background, args.rounds, args.concurrency)
                          if args.burst else None)
        finally:
            procs.stop()
    proven = [r for r in rows if r.optimal_cost and r.final_cost is not None]
    rest = [r for r in rows if not r.optimal_cost and r.final_cost is not None]
    ratios = [r.final_cost / r.optimal_cost for r in proven if r.final_cost and r.optimal_cost]
    summary = {"budget_s": args.budget, "proven_tasks": len(proven),
               "median_ratio": round(statistics.median(ratios), 3) if ratios else None,
               "max_ratio": round(max(ratios), 3) if ratios else None,
               "first_median_ratio": round(statistics.median(
                   [r.first_cost / r.optimal_cost for r in proven
                    if r.first_cost and r.optimal_cost]), 3) if proven else None,
               "unproven": [(r.task, r.first_cost, r.final_cost) for r in rest]}
    if args.json:
        print(json.dumps({"rows": [asdict(r) for r in rows], "summary": summary,
                          "latency": timing, "burst": bursts}, indent=2))
    else:
        if rows:
            print(_table(rows))
            print()
            print(json.dumps(summary))
        if timing is not None:
            print(json.dumps(timing))
        if bursts is not None:
            print(json.dumps(bursts))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
