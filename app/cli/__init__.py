"""``duplex``: the command line. Each command is a thin edge over the pipeline or the service."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from app.cli.common import EXIT_NOT_FOUND, EXIT_OK, EXIT_USAGE, PLAN_FORMATS, CLIError
from app.cli.domains import add_parsers as add_domain_parsers
from app.cli.planning import cmd_bench, cmd_plan, cmd_solve, cmd_validate
from app.cli.service import (
    cmd_keys_create,
    cmd_keys_list,
    cmd_keys_revoke,
    cmd_migrate,
    cmd_serve,
    cmd_worker,
)
from app.config import Settings
from app.planning import PlanningError, UnknownDomainError
from app.planning.downward import warm
from app.planning.improve import PlanQuality
from app.planning.quality import Quality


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

    p = sub.add_parser("domain", help="work on a domain's texts")
    add_domain_parsers(p.add_subparsers(dest="domain_command", required=True, metavar="ACTION"))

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
    p.add_argument("--quality", choices=[str(q) for q in Quality], default=str(Quality.FIRST),
                   help="first: the config's first plan (default); optimal: an optimal plan "
                   "when one is proven within the time limit, else the first plan")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("validate", help="validate a plan")
    p.add_argument("domain", help="a built-in domain id or a domain PDDL file")
    p.add_argument("problem", help="problem PDDL file")
    p.add_argument("plan", help="plan file (one '(action args)' per line)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("bench", help="benchmark systems on suite folders")
    p.add_argument("suite", nargs="+",
                   help="suite folder(s): domain.pddl + pNN.nl/pNN.pddl, or domain.pddl + "
                        "pNN.pddl alone (each text is then said in the domain's templates)")
    p.add_argument("--system", action="append", metavar="S",
                   help="oracle|rules|fast|full|llm-as-planner|llm+p (repeatable; default oracle), "
                        "or diagnose alone (Level-3 diagnostics on deleted init facts)")
    p.add_argument("--domain",
                   help="built-in domain id (default: the one named by each suite folder or its "
                        "PDDL, else a glossary drafted from its domain.pddl for the run)")
    p.add_argument("--time-limit", type=float, default=60.0, help="planner seconds per task")
    p.add_argument("--out", help="folder for JSON, Markdown and PNG reports; resumes a run there")
    p.add_argument("--repeat", type=int, default=1, help="run each task N times (mean success)")
    p.add_argument("--quality", choices=[str(q) for q in PlanQuality],
                   default=str(PlanQuality.FIRST),
                   help="after a valid plan: first (as answered), or improve|optimal (the "
                        "service's plan improvement, timed; the cost column then reflects it)")
    p.add_argument("--quality-budget", type=float, default=10.0, metavar="S",
                   help="seconds the improvement of one plan may search (default 10)")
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
        warm.use(settings.warm_translator)  # the planner commands solve without resources
        code: int = args.func(args, settings)
        return code
    except (CLIError, UnknownDomainError) as exc:
        print(f"duplex: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except PlanningError as exc:
        print(f"duplex: error: {exc}", file=sys.stderr)
        return EXIT_USAGE

__all__ = ["EXIT_NOT_FOUND", "EXIT_OK", "EXIT_USAGE", "CLIError", "build_parser", "main"]
