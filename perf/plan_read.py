"""What reading the attempt that found a job's plan costs: ``GET /v1/jobs/{id}/plan`` and each
``POST /v1/jobs/{id}/progress`` do it. ``list_attempts`` (every attempt with its LLM calls,
diagnostics and revision, filtered here) against ``list_plan_attempts`` with the revisions (the
plan's export) and without (a progress report), in turn on one SQLite job, median ms.

The job is a fast attempt and ``--rounds`` failed repair rounds before the attempt that succeeds;
each attempt holds ``--calls`` LLM calls whose prompt and answer are ``--prompt-kb`` kB each, and
ten diagnostics.

    python perf/plan_read.py [--rounds 0 6] [--calls 3] [--prompt-kb 20] [--repeats 60]
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import tempfile
import time
from collections.abc import Awaitable, Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker  # noqa: E402

from app.db import repo  # noqa: E402
from app.db.enums import AttemptOutcome, RoundKind, System  # noqa: E402
from app.db.migrate import upgrade_to_head  # noqa: E402
from app.db.session import make_engine, make_sessionmaker  # noqa: E402
from app.planning.model.diagnostics import Diagnostic  # noqa: E402

PLAN = ["(pick-up b1)", "(stack b1 b2)"]


async def _make_job(sessions: async_sessionmaker[AsyncSession], rounds: int, calls: int,
                    prompt: str) -> str:
    async with sessions() as session:
        job = await repo.create_job(session, tenant="perf", domain_id="blocksworld", task="t")
        revision = await repo.add_revision(session, job_id=job.id, source="mapper",
                                           pddl="(define (problem p) (:domain blocksworld))")
        for number in range(rounds + 1):
            last = number == rounds
            attempt = await repo.add_attempt(
                session, job_id=job.id, system=System.FAST if number == 0 else System.SLOW,
                round=number, kind=RoundKind.FAST if number == 0 else RoundKind.LLM_REPAIR,
                outcome=AttemptOutcome.SUCCEEDED if last else AttemptOutcome.FAILED,
                plan=PLAN if last else None, revision_id=revision.id)
            for _ in range(calls):
                await repo.add_llm_call(
                    session, job_id=job.id, attempt_id=attempt.id, purpose="repair",
                    model="large", base_url="http://127.0.0.1:9/v1",
                    messages=[{"role": "user", "content": prompt}],
                    response_format="json_schema", raw_response=prompt,
                    parsed={"answer": prompt}, prompt_tokens=5_000, completion_tokens=5_000,
                    latency_s=1.0)
            await repo.add_diagnostics(session, job_id=job.id, attempt_id=attempt.id,
                                       diagnostics=[Diagnostic(level=3, code="goal_unreachable",
                                                               message="m" * 200)] * 10)
        await session.commit()
        return job.id


async def _measure(rounds: int, args: argparse.Namespace, folder: Path) -> dict[str, float]:
    url = f"sqlite+aiosqlite:///{folder / f'rounds{rounds}.db'}"
    await upgrade_to_head(url)
    engine = make_engine(url)
    sessions = make_sessionmaker(engine)
    try:
        job_id = await _make_job(sessions, rounds, args.calls, "x" * (args.prompt_kb * 1000))

        async def every_attempt() -> None:
            async with sessions() as session:
                attempts = await repo.list_attempts(session, job_id)
                next(a for a in reversed(attempts)
                     if a.outcome == AttemptOutcome.SUCCEEDED and a.plan == PLAN)

        async def with_revisions() -> None:
            async with sessions() as session:
                (await repo.list_plan_attempts(session, job_id=job_id, plan=PLAN,
                                               with_revisions=True))[0]

        async def bare() -> None:
            async with sessions() as session:
                (await repo.list_plan_attempts(session, job_id=job_id, plan=PLAN))[0]

        reads: dict[str, Callable[[], Awaitable[None]]] = {
            "list_attempts": every_attempt, "with_revisions": with_revisions, "bare": bare}
        times: dict[str, list[float]] = {name: [] for name in reads}
        for _ in range(args.repeats):
            for name, read in reads.items():
                started = time.perf_counter()
                await read()
                times[name].append(time.perf_counter() - started)
        return {name: statistics.median(taken) * 1000 for name, taken in times.items()}
    finally:
        await engine.dispose()


async def _main(args: argparse.Namespace) -> None:
    with tempfile.TemporaryDirectory() as folder:
        print(f"{args.calls} LLM calls of {args.prompt_kb} kB an attempt, median of "
              f"{args.repeats} reads each, in turn\n\n"
              "| repair rounds | list_attempts ms | list_plan_attempts, with revisions (plan) "
              "| without (progress) |\n|---:|---:|---:|---:|")
        for rounds in args.rounds:
            ms = await _measure(rounds, args, Path(folder))
            print(f"| {rounds} | {ms['list_attempts']:.2f} | {ms['with_revisions']:.2f} "
                  f"| {ms['bare']:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, nargs="+", default=[0, 6])
    parser.add_argument("--calls", type=int, default=3)
    parser.add_argument("--prompt-kb", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=60)
    asyncio.run(_main(parser.parse_args()))


if __name__ == "__main__":
    main()
