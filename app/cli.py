"""``duplex``: the command line. Each command is a thin edge over the pipeline or the service."""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from collections.abc import AsyncIterator, Sequence
from contextlib import asynccontextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from app.config import AuthMode, Settings
from app.planning import (
    DomainLibrary,
    DomainSpec,
    PlanningError,
    SolverLimits,
    UnknownDomainError,
    load_library,
    prepare,
    validate_texts,
)
from app.planning.diagnose import outcome_diagnostics
from app.planning.downward.portfolio import planner_choices, solve_with
from app.planning.export.formats import PlanFormat

if TYPE_CHECKING:
    from sqlalchemy.ext.asyncio import AsyncSession

EXIT_OK, EXIT_NOT_FOUND, EXIT_USAGE = 0, 1, 2
PLAN_FORMATS = [f.value for f in PlanFormat]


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
    if config not in planner_choices():
        raise CLIError(f"unknown config '{config}'; known: {', '.join(planner_choices())}")
    result = solve_with(prepared.domain_text, prepared.problem_text, config=config,
                   limits=SolverLimits(time_limit_s=args.time_limit,
                                       memory_limit_mb=settings.planner_memory_limit_mb))
    data = {
        "status": str(result.outcome),
        "plan": list(result.plan),
        "cost": result.cost,
        "config": result.config,
        "planner_time_s": round(result.planner_time_s, 4),
        "message": result.message,
        "diagnostics": [d.to_json() for d in (*prepared.diagnostics, *outcome_diagnostics(
            prepared.domain_text, prepared.problem_text, result.outcome))],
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


def cmd_plan(args: argparse.Namespace, settings: Settings) -> int:
    from app.pipeline.evaluate import PlannerBudget
    from app.pipeline.fast import run_fast
    from app.resources import Role, open_resources

    library = _library(settings)
    spec = library.get(args.domain)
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
    _emit(args.json, data, text)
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

    options = BenchOptions(
        suites=tuple(Path(s) for s in args.suite),
        systems=tuple(dict.fromkeys(args.system or ["oracle"])),
        domain=args.domain, time_limit_s=args.time_limit,
        out=Path(args.out) if args.out else None, repeat=args.repeat,
        prompt_tokens=args.prompt_tokens,
    )
    try:
        data, text = run_bench(options, settings, _library(settings))
    except BenchUsageError as exc:
        raise CLIError(str(exc)) from exc
    print(json.dumps(data, indent=2) if args.json else text)
    return EXIT_OK


async def _prepare_database(settings: Settings) -> bool:
    """Migrate the embedded SQLite default; refuse an out-of-date shared database. Returns
    whether any unrevoked API key exists (for what ``serve`` says, never for its auth mode)."""
    from app.db import repo
    from app.db.migrate import SchemaOutOfDateError, ensure_schema

    try:
        await ensure_schema(settings.database_url)
    except SchemaOutOfDateError as exc:
        raise CLIError(str(exc)) from exc
    async with _session(settings) as session:
        return await repo.has_active_api_keys(session)


@asynccontextmanager
async def _session(settings: Settings) -> AsyncIterator[AsyncSession]:
    from app.db.session import make_engine, make_sessionmaker

    engine = make_engine(settings.database_url)
    try:
        async with make_sessionmaker(engine)() as session:
            yield session
    finally:
        await engine.dispose()


def _auth_notice(mode: AuthMode, keys_exist: bool) -> str:
    """What ``duplex serve`` says about its auth mode at start-up."""
    if mode is AuthMode.KEYS:
        if keys_exist:
            return "duplex: auth: keys (every API request needs an API key)"
        return ("duplex: auth: keys, and no API key exists yet: every API request is answered "
                "401 until one is made with 'duplex keys create --tenant NAME --admin'")
    text = "duplex: auth: none (no API key needed; clients on this machine only)"
    if keys_exist:
        # Said aloud: keys made for this server are not required by it.
        text += "; warning: API keys exist but are not required: set DUPLEX_AUTH=keys for that"
    return text


def cmd_serve(args: argparse.Namespace, settings: Settings) -> int:
    import uvicorn

    from app.api.auth import AuthConfigError
    from app.logging_setup import configure_logging
    from app.main import create_app

    configure_logging(settings.log_level)
    try:
        app = create_app(settings, host=args.host)
    except AuthConfigError as exc:
        raise CLIError(str(exc)) from exc
    print(_auth_notice(app.state.auth_mode, asyncio.run(_prepare_database(settings))),
          file=sys.stderr)
    queue = "arq workers via Redis" if settings.redis_url else "in-process worker"
    print(f"duplex: serving on http://{args.host}:{args.port} (API docs at /docs; "
          f"slow system: {queue})", file=sys.stderr, flush=True)
    # access_log off: RequestContextMiddleware writes the one access line, with the request id.
    uvicorn.run(app, host=args.host, port=args.port, log_config=None,
                access_log=False, timeout_graceful_shutdown=30)
    return EXIT_OK


def cmd_worker(args: argparse.Namespace, settings: Settings) -> int:
    if not settings.redis_url:
        raise CLIError("'duplex worker' needs REDIS_URL; without it 'duplex serve' runs the slow "
                       "system in-process")
    from arq.worker import create_worker

    from app.logging_setup import configure_logging
    from workers.main import WorkerSettings, run_until_stopped

    configure_logging(settings.log_level)
    run_until_stopped(create_worker(WorkerSettings))  # type: ignore[arg-type]
    return EXIT_OK


def cmd_migrate(args: argparse.Namespace, settings: Settings) -> int:
    from app.db.migrate import schema_status, upgrade_to_head

    async def main() -> str:
        await upgrade_to_head(settings.database_url)
        status = await schema_status(settings.database_url)
        return status.current or "none"

    print(f"duplex: database at revision {asyncio.run(main())}")
    return EXIT_OK


def cmd_keys_create(args: argparse.Namespace, settings: Settings) -> int:
    from app.db import repo

    async def main() -> tuple[str, str]:
        await _prepare_database(settings)
        async with _session(settings) as session:
            row, secret = await repo.create_api_key(
                session, tenant=args.tenant, name=args.name or args.tenant, is_admin=args.admin)
            await session.commit()
            return str(row.id), str(secret)

    key_id, secret = asyncio.run(main())
    _emit(args.json, {"id": key_id, "tenant": args.tenant, "admin": args.admin, "key": secret},
          f"API key for tenant '{args.tenant}'{' (admin)' if args.admin else ''}, shown once:\n"
          f"{secret}")
    return EXIT_OK


def cmd_keys_list(args: argparse.Namespace, settings: Settings) -> int:
    from app.db import repo

    async def main() -> list[dict[str, Any]]:
        await _prepare_database(settings)
        async with _session(settings) as session:
            rows = await repo.list_api_keys(session, tenant=args.tenant)
            # Never the hash: the prefix is what tells keys apart.
            return [{"id": k.id, "tenant": k.tenant, "name": k.name, "prefix": k.prefix,
                     "admin": k.is_admin, "created_at": k.created_at.isoformat(),
                     "revoked_at": k.revoked_at.isoformat() if k.revoked_at else None}
                    for k in rows]

    items = asyncio.run(main())
    lines = [f"{k['id']}  prefix={k['prefix']}  tenant={k['tenant']}  name={k['name']}"
             f"{'  admin' if k['admin'] else ''}  created {k['created_at']}"
             f"{'  revoked ' + k['revoked_at'] if k['revoked_at'] else ''}" for k in items]
    _emit(args.json, {"items": items}, "\n".join(lines) or "no API keys")
    return EXIT_OK


def cmd_keys_revoke(args: argparse.Namespace, settings: Settings) -> int:
    from app.api.auth import KEY_CACHE_TTL_S
    from app.db import repo

    async def main() -> bool:
        await _prepare_database(settings)
        async with _session(settings) as session:
            revoked = bool(await repo.revoke_api_key(session, key_id=args.key_id))
            await session.commit()
            return revoked

    if not asyncio.run(main()):
        print(f"duplex: no active key with id '{args.key_id}' (see 'duplex keys list')",
              file=sys.stderr)
        return EXIT_NOT_FOUND
    _emit(args.json, {"id": args.key_id, "revoked": True},
          f"revoked key {args.key_id}: servers refuse it within {KEY_CACHE_TTL_S:g} s")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="duplex",
        description="DUPLEX planning service: LLM fact extraction + classical planning.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("serve", help="run the HTTP API (and the in-process worker without Redis)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.set_defaults(func=cmd_serve)

    p = sub.add_parser("worker", help="run an arq worker of the slow system (needs REDIS_URL)")
    p.set_defaults(func=cmd_worker)

    p = sub.add_parser("migrate", help="apply database migrations (alembic upgrade head)")
    p.set_defaults(func=cmd_migrate)

    p = sub.add_parser("keys", help="manage API keys")
    keys = p.add_subparsers(dest="keys_command", required=True, metavar="ACTION")
    k = keys.add_parser("create", help="create an API key (the secret is printed once)")
    k.add_argument("--tenant", required=True, help="the tenant the key acts for")
    k.add_argument("--name", help="a label for the key")
    k.add_argument("--admin", action="store_true", help="may register and delete domains")
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=cmd_keys_create)
    k = keys.add_parser("list", help="list API keys (id, tenant, prefix; never the secret)")
    k.add_argument("--tenant", help="only this tenant's keys")
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=cmd_keys_list)
    k = keys.add_parser("revoke", help="revoke an API key (servers refuse it within seconds)")
    k.add_argument("key_id", metavar="KEY_ID", help="the key's id, as 'duplex keys list' shows")
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=cmd_keys_revoke)

    p = sub.add_parser("plan", help="run the whole pipeline locally on one task (no server)")
    p.add_argument("--domain", required=True, help="built-in domain id")
    p.add_argument("task", help="the task in plain language")
    p.add_argument("--observation", help="file: text, extraction-format facts, or a scene graph")
    p.add_argument("--time-limit", type=float, default=10.0, help="planner seconds (default 10)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print the structured result")
    out.add_argument("--format", choices=PLAN_FORMATS,
                     help="print only the plan: json (step by step), pddl (a plan file) or bt "
                     "(a BehaviorTree.CPP v4 tree)")
    p.add_argument("--checks", action="store_true",
                   help="with --format bt: check each step's preconditions before its action")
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

    p = sub.add_parser("bench", help="benchmark systems on suite folders")
    p.add_argument("suite", nargs="+", help="suite folder(s): domain.pddl + pNN.nl/pNN.pddl")
    p.add_argument("--system", action="append", metavar="S",
                   help="oracle|rules|fast|full|llm-as-planner|llm+p (repeatable; default oracle), "
                        "or diagnose alone (Level-3 diagnostics on deleted init facts)")
    p.add_argument("--domain", help="built-in domain id (default: each suite folder's name)")
    p.add_argument("--time-limit", type=float, default=60.0, help="planner seconds per task")
    p.add_argument("--out", help="folder for JSON, Markdown and PNG reports; resumes a run there")
    p.add_argument("--repeat", type=int, default=1, help="run each task N times (mean success)")
    p.add_argument("--prompt-tokens", action="store_true",
                   help="only measure prompt tokens per task (fast vs llm+p); no LLM needed")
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
