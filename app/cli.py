"""``duplex``: the command line. Each command is a thin edge over the pipeline or the service."""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from collections.abc import AsyncIterator, Sequence
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from app.config import Settings
from app.planning.domain_library import DomainLibrary, load_library
from app.planning.domain_spec import DomainSpec
from app.planning.errors import PlanningError
from app.planning.solve import SolverLimits, available_configs, solve
from app.planning.validate import validate_texts
from app.problem_input import UnknownDomainError, prepare

EXIT_OK, EXIT_NOT_FOUND, EXIT_USAGE = 0, 1, 2


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


def _read(path: str, what: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CLIError(f"cannot read {what} '{path}': {exc}") from exc


def _library(settings: Settings, *, validate: bool = False) -> DomainLibrary:
    return load_library(settings.domains_dir, validate=validate)


def _domain_arg(settings: Settings, value: str) -> tuple[DomainSpec | None, str | None]:
    """A DOMAIN argument is a built-in id (or alias) or a PDDL file."""
    path = Path(value)
    if path.is_file():
        return None, _read(value, "domain")
    spec = _library(settings).get(value)
    if spec is None:
        raise CLIError(f"'{value}' is neither a domain file nor a known domain id")
    return spec, None


def _emit(as_json: bool, data: dict[str, Any], text: str) -> None:
    print(json.dumps(data, indent=2) if as_json else text)


def cmd_solve(args: argparse.Namespace, settings: Settings) -> int:
    spec, domain_text = _domain_arg(settings, args.domain)
    problem = _read(args.problem, "problem")
    prepared = prepare(spec=spec, domain_text=domain_text, problem_text=problem)
    config = args.config or prepared.default_config
    if config not in available_configs():
        raise CLIError(f"unknown config '{config}'; known: {', '.join(available_configs())}")
    result = solve(prepared.domain_text, prepared.problem_text, config=config,
                   limits=SolverLimits(time_limit_s=args.time_limit,
                                       memory_limit_mb=settings.planner_memory_limit_mb))
    data = {
        "status": str(result.outcome),
        "plan": list(result.plan),
        "cost": result.cost,
        "config": result.config,
        "planner_time_s": round(result.planner_time_s, 4),
        "message": result.message,
        "diagnostics": [d.to_json() for d in prepared.diagnostics],
    }
    lines = [f"{result.outcome}: {result.message}".rstrip(": ")]
    lines += [*result.plan]
    if result.cost is not None:
        lines.append(f"; cost = {result.cost} ({result.config}, {result.planner_time_s:.2f} s)")
    _emit(args.json, data, "\n".join(lines))
    return EXIT_OK if str(result.outcome) == "solved" else EXIT_NOT_FOUND


def cmd_validate(args: argparse.Namespace, settings: Settings) -> int:
    spec, domain_text = _domain_arg(settings, args.domain)
    problem = _read(args.problem, "problem")
    plan = _read(args.plan, "plan")
    prepared = prepare(spec=spec, domain_text=domain_text, problem_text=problem)
    verdict = validate_texts(prepared.domain_text, prepared.problem_text, plan)
    data = verdict.to_json()
    text = "valid" if verdict.valid else f"invalid: {verdict.reason}"
    if verdict.valid and verdict.cost is not None:
        text += f" (cost {verdict.cost})"
    _emit(args.json, data, text)
    return EXIT_OK if verdict.valid else EXIT_NOT_FOUND


@asynccontextmanager
async def _fast_context(settings: Settings, *, use_llm: bool) -> AsyncIterator[Any]:
    import httpx

    from app.llm.client import LLMClient
    from app.pipeline.fast import FastContext

    slots = asyncio.Semaphore(settings.planner_concurrency)
    config = settings.fast_llm() if use_llm else None
    if config is None:
        yield FastContext(llm=None, planner_slots=slots)
        return
    async with httpx.AsyncClient() as http:
        yield FastContext(llm=LLMClient(config, http), planner_slots=slots)


def cmd_plan(args: argparse.Namespace, settings: Settings) -> int:
    from app.pipeline.evaluate import PlannerBudget
    from app.pipeline.fast import run_fast

    spec = _library(settings).get(args.domain)
    if spec is None:
        raise CLIError(f"unknown domain '{args.domain}'")
    observation: Any = None
    if args.observation:
        raw = _read(args.observation, "observation")
        try:
            observation = json.loads(raw)
        except json.JSONDecodeError:
            observation = raw
    budget = PlannerBudget(limits=SolverLimits(time_limit_s=args.time_limit,
                                               memory_limit_mb=settings.planner_memory_limit_mb))

    async def main() -> Any:
        async with _fast_context(settings, use_llm=True) as ctx:
            return await run_fast(ctx, spec, args.task, observation, budget=budget)

    attempt = asyncio.run(main())
    data = {
        "domain": spec.id,
        "status": "succeeded" if attempt.succeeded else "failed",
        "extractor": attempt.extractor,
        **attempt.summary(),
    }
    if attempt.succeeded:
        text = "\n".join(
            [f"Plan ({len(attempt.plan)} steps, extractor: {attempt.extractor}):"]
            + [f"{i}. {w}" for i, w in enumerate(attempt.plan_words, 1)]
        )
    else:
        problems = [f"- [{d.code}] {d.message}" for d in attempt.diagnostics
                    if str(d.severity) != "info"][:10]
        text = "\n".join([f"No plan ({attempt.failure_reason}): {attempt.failure_message}",
                          *problems])
    _emit(args.json, data, text)
    return EXIT_OK if attempt.succeeded else EXIT_NOT_FOUND


def cmd_bench(args: argparse.Namespace, settings: Settings) -> int:
    from app.bench.runner import SYSTEMS, run_suite
    from app.bench.suite import load_suite
    from app.pipeline.evaluate import PlannerBudget

    if args.system not in SYSTEMS:
        raise CLIError(f"unknown system '{args.system}'; choose one of {', '.join(SYSTEMS)}")
    suite = load_suite(Path(args.suite))
    library = _library(settings)
    spec = library.get(args.domain or suite.name)
    if spec is None:
        raise CLIError(
            f"no built-in domain '{args.domain or suite.name}'; name one with --domain"
        )
    budget = PlannerBudget(limits=SolverLimits(time_limit_s=args.time_limit,
                                               memory_limit_mb=settings.planner_memory_limit_mb))

    def progress(outcome: Any) -> None:
        if not args.json:
            mark = "ok " if outcome.valid else "-- "
            print(f"{mark}{outcome.id}: {outcome.status} ({outcome.time_s:.2f} s) "
                  f"{outcome.message[:100]}", file=sys.stderr)

    async def main() -> Any:
        async with _fast_context(settings, use_llm=args.system != "rules") as ctx:
            return await run_suite(args.system, ctx, spec, suite, budget, progress=progress)

    report = asyncio.run(main())
    data = report.to_json()
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{suite.name}-{args.system}.json").write_text(json.dumps(data, indent=2))
    _emit(args.json, data,
          f"{suite.name} [{args.system}]: {data['solved']}/{data['total']} solved "
          f"({data['success_rate']:.0%})")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="duplex",
        description="DUPLEX planning service: LLM fact extraction + classical planning.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("plan", help="run the whole pipeline locally on one task (no server)")
    p.add_argument("--domain", required=True, help="built-in domain id")
    p.add_argument("task", help="the task in plain language")
    p.add_argument("--observation", help="file: text, extraction-format facts, or a scene graph")
    p.add_argument("--time-limit", type=float, default=10.0, help="planner seconds (default 10)")
    p.add_argument("--json", action="store_true", help="print the structured result")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("solve", help="run the planner only")
    p.add_argument("domain", help="a built-in domain id or a domain PDDL file")
    p.add_argument("problem", help="problem PDDL file")
    p.add_argument("--config", help="search configuration (default: the domain's, or lama-first)")
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds (default 60)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("validate", help="validate a plan")
    p.add_argument("domain", help="a built-in domain id or a domain PDDL file")
    p.add_argument("problem", help="problem PDDL file")
    p.add_argument("plan", help="plan file (one '(action args)' per line)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("bench", help="benchmark a system on a suite folder")
    p.add_argument("suite", help="suite folder (domain.pddl + pNN.nl/pNN.pddl)")
    p.add_argument("--system", default="oracle", help="oracle|rules|fast|full|llm-as-planner|llm+p")
    p.add_argument("--domain", help="built-in domain id (default: the suite folder's name)")
    p.add_argument("--time-limit", type=float, default=60.0, help="planner seconds per task")
    p.add_argument("--out", help="folder for the JSON report")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        settings = Settings()
        code: int = args.func(args, settings)
        return code
    except (CLIError, UnknownDomainError) as exc:
        print(f"duplex: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except PlanningError as exc:
        print(f"duplex: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    raise SystemExit(main())
