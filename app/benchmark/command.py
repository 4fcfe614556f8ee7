"""``duplex bench`` behind the CLI: resolve suites, domains and systems, run, write the outputs.

``app.cli.cmd_bench`` only reads its arguments into ``BenchOptions`` and prints what
``run_bench`` returns; a ``BenchUsageError`` becomes the CLI's one-line error (exit 2).
"""

from __future__ import annotations

import asyncio
import itertools
import re
import sys
from collections.abc import AsyncIterator, Sequence
from contextlib import AsyncExitStack, asynccontextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from app.benchmark import prompt_tokens
from app.benchmark.diagnosis import DIAGNOSE, run_diagnosis
from app.benchmark.outcome import FULL, BenchReport
from app.benchmark.progress import Progress
from app.benchmark.report import reports_json, write_outputs
from app.benchmark.runner import LLM_SYSTEMS, SYSTEMS, BenchJob, run_jobs
from app.benchmark.scores import SECTIONS
from app.benchmark.slow_db import open_slow_store
from app.benchmark.store import TaskStore
from app.benchmark.suite import Suite, SuiteError, load_suites, with_said_texts
from app.benchmark.systems import BenchContext
from app.benchmark.table import success_table
from app.config import Settings
from app.pipeline.evaluate import PlannerBudget
from app.planning import DomainLibrary, DomainSpec, PlanningError
from app.planning.domains import validate_spec
from app.planning.draft import draft_domain
from app.planning.improve import PlanQuality
from app.planning.model import PDDLParseError, parse_domain

PROMPT_TOKENS_MD = "prompt_tokens.md"
PROMPT_TOKENS_JSON = "prompt_tokens.json"


class BenchUsageError(Exception):
    """The bench command was asked for something it cannot do (unknown system, no LLM...)."""


@dataclass(frozen=True)
class BenchOptions:
    suites: tuple[Path, ...]
    systems: tuple[str, ...] = ("oracle",)
    domain: str | None = None
    """Built-in domain id for every suite; None: each suite folder's name (or PDDL name)."""
    time_limit_s: float = 60.0
    out: Path | None = None
    repeat: int = 1
    prompt_tokens: bool = False
    progress: bool = True
    quality: PlanQuality = PlanQuality.FIRST
    """After a valid plan: nothing (``first``), or the service's improvement (``improve``,
    ``optimal``) within ``quality_budget_s`` (``app.benchmark.improve``)."""
    quality_budget_s: float = 10.0


def check_systems(systems: Sequence[str], settings: Settings) -> None:
    """Raise ``BenchUsageError`` for an unknown system or an LLM system without an LLM."""
    for system in systems:
        if system not in SYSTEMS:
            raise BenchUsageError(
                f"unknown system '{system}'; choose from {', '.join(SYSTEMS)}"
            )
    needing = [s for s in systems if s in LLM_SYSTEMS]
    if needing and settings.fast_llm() is None:
        raise BenchUsageError(
            f"system '{needing[0]}' needs an LLM: set DUPLEX_FAST_LLM_BASE_URL (an "
            "OpenAI-compatible server, e.g. http://localhost:8000/v1), and DUPLEX_FAST_LLM_MODEL "
            "and DUPLEX_FAST_LLM_API_KEY where it needs them"
        )


@dataclass(frozen=True)
class ResolvedSuite:
    """A suite, the domain it runs with, and what the run did to get there (said on stderr)."""

    suite: Suite
    spec: DomainSpec
    notes: tuple[str, ...] = ()


def resolve_spec(library: DomainLibrary, suite: Suite, domain: str | None, *,
                 taken: frozenset[str] = frozenset()) -> ResolvedSuite:
    """The domain a suite is run with: the built-in ``domain``, else the built-in named by the
    folder, else by the suite's PDDL domain name (ids and aliases both count), else, without
    ``domain``, a glossary drafted from the suite's domain PDDL for this run (as ``POST
    /v1/domains`` drafts one), under an id none of ``taken`` (the run's other drafted
    domains) has. A suite of problems without texts gets them said in that domain's templates."""
    names = [domain] if domain else [suite.name]
    if not domain:
        with suppress(PDDLParseError):  # a broken domain.pddl fails later, with its reason
            pddl_name = parse_domain(suite.domain_text).name
            names.extend(dict.fromkeys((pddl_name, pddl_name.lower())))
    spec = next((found for name in names if (found := library.get(name)) is not None), None)
    notes: list[str] = []
    if spec is None:
        if domain:
            raise BenchUsageError(f"suite '{suite.path}': no built-in domain '{domain}'")
        spec = _drafted(suite, taken | frozenset(s.id for s in library))
        notes.append(f"suite '{suite.name}': no built-in domain '{names[0]}': its glossary "
                     f"was drafted from its domain PDDL for this run (id '{spec.id}')")
    said, left_out = with_said_texts(suite, spec)
    if suite.texts_said:
        notes.append(f"suite '{suite.name}' has no task texts: {len(said.tasks)} were said from "
                     "their ground truths in the domain's templates")
    notes.extend(f"suite '{suite.name}': {note}" for note in left_out)
    return ResolvedSuite(said, spec, tuple(notes))


def _drafted(suite: Suite, taken: frozenset[str]) -> DomainSpec:
    """The suite's drafted domain; where its PDDL's name is an id ``taken`` holds (one a problem
    suites of one folder, a built-in's), the id is the suite's name, made unique."""
    try:
        _yaml, spec = draft_domain(suite.domain_text)
        if spec.id in taken:
            stem = re.sub(r"[^a-z0-9_-]+", "-", suite.name.lower()).strip("-_")[:56] or "suite"
            stem = stem if stem[0].isalpha() else f"s-{stem}"
            unique = next(f"{stem}-{n}" if n else stem for n in itertools.count()
                          if (f"{stem}-{n}" if n else stem) not in taken)
            _yaml, spec = draft_domain(suite.domain_text, domain_id=unique)
        validate_spec(spec)
    except PlanningError as exc:
        raise BenchUsageError(f"suite '{suite.path}': no built-in domain fits, and none could "
                              f"be drafted from its domain PDDL: {exc}") from exc
    return spec


def _with_drafted(library: DomainLibrary, resolved: Sequence[ResolvedSuite]) -> DomainLibrary:
    """The library the run uses: the built-ins and the domains drafted for it (the full
    system's slow rounds look their job's domain up by id)."""
    drafted = {r.spec.id: r.spec for r in resolved if library.get(r.spec.id) is not r.spec}
    return DomainLibrary({**library.builtin, **drafted}) if drafted else library


def _resolve_all(options: BenchOptions, library: DomainLibrary,
                 err: TextIO) -> list[ResolvedSuite]:
    """Every suite with its domain. Of several suites, one that cannot run (not a suite, or
    no domain fits and none can be drafted) is left out with its reason on ``err``; with none left, or a
    single suite, that reason is the ``BenchUsageError``."""
    resolved: list[ResolvedSuite] = []
    refused: list[str] = []
    single = len(options.suites) == 1
    for path in options.suites:
        try:
            suites = load_suites(path)
        except SuiteError as exc:
            if single:
                raise
            refused.append(str(exc))
            continue
        single = single and len(suites) == 1
        for suite in suites:
            try:
                taken = frozenset(r.spec.id for r in resolved)
                resolved.append(resolve_spec(library, suite, options.domain, taken=taken))
            except BenchUsageError as exc:
                if single:
                    raise
                refused.append(str(exc))
    if not resolved:
        raise BenchUsageError(f"no suite can run; the first: {refused[0]}")
    for reason in refused:
        print(f"duplex: warning: left out: {reason}", file=err)
    for note in (note for r in resolved for note in r.notes):
        print(f"duplex: note: {note}", file=err)
    return resolved


def _jobs(options: BenchOptions, resolved: Sequence[ResolvedSuite]) -> list[BenchJob]:
    return [BenchJob(r.suite, r.spec, system) for r in resolved for system in options.systems]


@asynccontextmanager
async def _context(settings: Settings, options: BenchOptions,
                   library: DomainLibrary) -> AsyncIterator[BenchContext]:
    from app.resources import Role, open_resources

    budget = PlannerBudget(limits=settings.planner_limits(options.time_limit_s))
    # The slow system plans with its own (the paper's) budget, as in the service.
    slow_budget = PlannerBudget(limits=settings.slow_limits())
    async with AsyncExitStack() as stack:
        # Offline systems only: no model client at all, whatever DUPLEX_*_LLM_* say.
        resources = await stack.enter_async_context(open_resources(
            settings, Role.BENCH, llm=bool(LLM_SYSTEMS & set(options.systems)), library=library))
        store = None
        if FULL in options.systems:  # only full needs the database
            store = await stack.enter_async_context(
                open_slow_store(options.out, library, lease_s=settings.job_lease_s,
                                migrations=settings.migrations_dir))
        yield BenchContext(
            llm=resources.fast.llm, slow_llm=resources.slow.slow_llm,
            planner_slots=resources.fast.planner_slots, budget=budget, slow_budget=slow_budget,
            max_rounds=settings.max_repair_rounds, slow_store=store,
            quality=options.quality, quality_budget_s=options.quality_budget_s,
        )


def _summary_line(report: BenchReport) -> str:
    data = report.to_json()
    line = (f"{report.suite} [{report.system}]: {data['solved']}/{report.total} solved "
            f"({report.success_rate:.0%})")
    if "fast_solved" in data:
        line += f"; fast alone {data['fast_solved']}/{report.total}"
    line += f"; {report.wrong_successes} wrong successes"
    scores = report.extraction_scores
    if scores is not None:
        line += "; extraction P/R " + ", ".join(
            f"{name} {getattr(scores, name).precision:.2f}/{getattr(scores, name).recall:.2f}"
            for name in SECTIONS)
    ratios = report.cost_ratios
    if ratios.median is not None and ratios.max is not None:
        line += (f"; cost ratio median {ratios.median:.2f}, max {ratios.max:.2f} over "
                 f"{ratios.tasks} tasks")
    if report.quality != str(PlanQuality.FIRST):
        line += (f"; quality {report.quality}: {report.improved_tasks} improved, "
                 f"{report.proven_optimal_tasks} proven optimal")
    first = data["median_time_to_first_s"]
    if first is not None:
        line += f"; first plan {first:.2f} s, best plan {data['median_time_to_best_s']:.2f} s"
    return line


def _summary(reports: Sequence[BenchReport]) -> str:
    lines = [_summary_line(r) for r in reports]
    if len(reports) > 1:
        table = success_table(reports)
        for system in table.systems:
            line = f"average [{system}]: {100 * (table.average(system) or 0.0):.1f} %"
            cost = table.overall_cost_ratio(system)
            lines.append(line if cost is None else f"{line}; median cost ratio {cost:.2f}")
    return "\n".join(lines)


def run_bench(options: BenchOptions, settings: Settings, library: DomainLibrary, *,
              stderr: TextIO | None = None) -> tuple[Any, str]:
    """Run the benchmark; return (the --json data, the text summary)."""
    err = stderr if stderr is not None else sys.stderr
    if options.repeat < 1:
        raise BenchUsageError(f"--repeat must be at least 1, not {options.repeat}")
    if not 0 < options.quality_budget_s < float("inf"):
        raise BenchUsageError(f"--quality-budget must be a positive number of seconds, not "
                              f"{options.quality_budget_s}")
    if options.prompt_tokens:
        return _prompt_tokens(options, _resolve_all(options, library, err))
    if DIAGNOSE in options.systems:
        if len(options.systems) > 1:
            raise BenchUsageError(f"--system {DIAGNOSE} runs alone")
        return run_diagnosis(options.suites, limits=settings.planner_limits(options.time_limit_s),
                             out=options.out)
    check_systems(options.systems, settings)
    resolved = _resolve_all(options, library, err)
    library = _with_drafted(library, resolved)
    jobs = _jobs(options, resolved)
    total = sum(len(job.suite.tasks) for job in jobs) * options.repeat
    progress = Progress(total, stream=err, enabled=options.progress)
    store = TaskStore(options.out)

    async def main() -> list[BenchReport]:
        async with _context(settings, options, library) as ctx:
            return await run_jobs(ctx, jobs, repeat=options.repeat, store=store,
                                  progress=progress)

    reports = asyncio.run(main())
    if options.out is not None:
        write_outputs(options.out, reports,
                      warn=lambda message: print(f"duplex: warning: {message}", file=err))
    return reports_json(reports), _summary(reports)


def _prompt_tokens(options: BenchOptions, resolved: Sequence[ResolvedSuite]
                   ) -> tuple[Any, str]:
    import json

    sizes = [prompt_tokens.measure(r.suite, r.spec) for r in resolved]
    text = prompt_tokens.markdown(sizes)
    data = [s.to_json() for s in sizes]
    if options.out is not None:
        options.out.mkdir(parents=True, exist_ok=True)
        (options.out / PROMPT_TOKENS_MD).write_text(text, encoding="utf-8")
        (options.out / PROMPT_TOKENS_JSON).write_text(json.dumps(data, indent=2),
                                                      encoding="utf-8")
    return data, text.rstrip("\n")
