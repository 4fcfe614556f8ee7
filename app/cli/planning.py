"""``duplex solve``, ``validate``, ``plan`` and ``bench``: thin edges over the planning core."""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from app.cli.common import (
    EXIT_NOT_FOUND,
    EXIT_OK,
    CLIError,
    domain_arg,
    emit,
    open_library,
    read_input,
)
from app.config import Settings
from app.planning import (
    DomainSpec,
    outcome_diagnostics,
    prepare,
    validate_texts,
)
from app.planning.downward import planner_choices
from app.planning.quality import Quality, solve_for_quality

if TYPE_CHECKING:
    pass


def cmd_solve(args: argparse.Namespace, settings: Settings) -> int:
    spec, domain_text = domain_arg(settings, args.domain)
    problem = read_input(args.problem, "problem")
    prepared = prepare(spec=spec, domain_text=domain_text, problem_text=problem)
    config = args.config or prepared.default_config
    if config not in planner_choices():
        raise CLIError(f"unknown config '{config}'; known: {', '.join(planner_choices())}")
    answered = solve_for_quality(
        prepared.domain_text, prepared.problem_text, quality=Quality(args.quality),
        config=config, limits=settings.planner_limits(args.time_limit))
    result = answered.result
    data = {
        "status": str(result.outcome),
        "plan": list(result.plan),
        "cost": result.cost,
        "lower_bound": answered.lower_bound,
        "optimal": answered.optimal,
        "quality": str(answered.quality),
        "config": result.config,
        "planner_time_s": round(result.planner_time_s, 4),
        "message": result.message,
        "diagnostics": [d.to_json() for d in (*prepared.diagnostics, *outcome_diagnostics(
            prepared.domain_text, prepared.problem_text, result.outcome))],
    }
    lines = [f"{result.outcome}: {result.message}".rstrip(": ")]
    lines += [*result.plan]
    if result.cost is not None:
        proof = "optimal" if answered.optimal else (
            f"lower bound {answered.lower_bound}" if answered.lower_bound is not None else "")
        shown = ", ".join(filter(None, (result.config, proof, f"{result.planner_time_s:.2f} s")))
        lines.append(f"; cost = {result.cost} ({shown})")
    emit(args.json, data, "\n".join(lines))
    return EXIT_OK if str(result.outcome) == "solved" else EXIT_NOT_FOUND


def cmd_validate(args: argparse.Namespace, settings: Settings) -> int:
    spec, domain_text = domain_arg(settings, args.domain)
    problem = read_input(args.problem, "problem")
    plan = read_input(args.plan, "plan")
    prepared = prepare(spec=spec, domain_text=domain_text, problem_text=problem)
    verdict = validate_texts(prepared.domain_text, prepared.problem_text, plan)
    data = verdict.to_json()
    text = "valid" if verdict.valid else f"invalid: {verdict.reason}"
    if verdict.valid and verdict.cost is not None:
        text += f" (cost {verdict.cost})"
    emit(args.json, data, text)
    return EXIT_OK if verdict.valid else EXIT_NOT_FOUND


def cmd_plan(args: argparse.Namespace, settings: Settings) -> int:
    from app.pipeline.evaluate import PlannerBudget
    from app.pipeline.fast import run_fast
    from app.resources import Role, open_resources

    library = open_library(settings)
    spec = library.get(args.domain)
    if spec is None:
        raise CLIError(f"unknown domain '{args.domain}'")
    observation: Any = None
    if args.observation:
        raw = read_input(args.observation, "observation")
        try:
            observation = json.loads(raw)
        except json.JSONDecodeError:
            observation = raw
    budget = PlannerBudget(limits=settings.planner_limits(args.time_limit))

    async def main() -> Any:
        async with open_resources(settings, Role.CLI, library=library) as resources:
            return await run_fast(resources.fast, spec, args.task, observation, budget=budget)

    attempt = asyncio.run(main())
    if args.format is not None:
        return _print_plan_export(args, spec, attempt)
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
    emit(args.json, data, text)
    return EXIT_OK if attempt.succeeded else EXIT_NOT_FOUND


def _print_plan_export(args: argparse.Namespace, spec: DomainSpec, attempt: Any) -> int:
    """``duplex plan --format``: the plan alone, as ``GET /v1/jobs/{id}/plan`` serves it."""
    from app.planning.export import export, parse_format, structured_plan
    from app.planning.model.pddl import parse_task

    if not attempt.succeeded or attempt.problem_pddl is None:
        print(f"duplex: error: no plan to print ({attempt.failure_reason}): "
              f"{attempt.failure_message}", file=sys.stderr)
        return EXIT_NOT_FOUND
    fmt = parse_format(args.format)
    plan = structured_plan(parse_task(spec.pddl_text, attempt.problem_pddl), attempt.plan,
                           spec.glossary)
    body = export(plan, fmt, checks=args.checks)
    # The text formats end with their own newline.
    sys.stdout.write(body if isinstance(body, str) else json.dumps(body, indent=2) + "\n")
    return EXIT_OK


def cmd_bench(args: argparse.Namespace, settings: Settings) -> int:
    from app.benchmark.command import BenchOptions, BenchUsageError, run_bench
    from app.planning.improve import PlanQuality

    options = BenchOptions(
        suites=tuple(Path(s) for s in args.suite),
        systems=tuple(dict.fromkeys(args.system or ["oracle"])),
        domain=args.domain, time_limit_s=args.time_limit,
        out=Path(args.out) if args.out else None, repeat=args.repeat,
        prompt_tokens=args.prompt_tokens, quality=PlanQuality(args.quality),
        quality_budget_s=args.quality_budget,
    )
    try:
        data, text = run_bench(options, settings, open_library(settings))
    except BenchUsageError as exc:
        raise CLIError(str(exc)) from exc
    print(json.dumps(data, indent=2) if args.json else text)
    return EXIT_OK
