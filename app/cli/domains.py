"""``duplex domain``: a domain's texts, drafted (``draft``) and checked (``check``) here, and
registered (``add``), changed as a new version (``update``) and read (``get``) on a server.

``draft`` and ``check`` need no server. ``add``, ``update`` and ``get`` talk to one over HTTP
with the Python client: ``--url`` (default ``$DUPLEX_URL``, else http://127.0.0.1:8000) and
``--api-key`` (default ``$DUPLEX_API_KEY``); a refusal prints the server's problem detail and
exits 1, a server out of reach exits 2."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

import httpx

from app.cli.common import EXIT_NOT_FOUND, EXIT_OK, CLIError, read_input
from app.client import DuplexClient, DuplexError
from app.config import Settings
from app.planning.domain_check import Finding, check_domain
from app.planning.domains import DomainSpec, load_domain
from app.planning.draft import draft_yaml
from app.planning.model import PlanningError

DEFAULT_URL = "http://127.0.0.1:8000"
YAML_SUFFIXES = (".yaml", ".yml")


def cmd_domain_draft(args: argparse.Namespace, settings: Settings) -> int:
    pddl = read_input(args.domain_file, "domain")
    problem = read_input(args.problem, "problem") if args.problem else None
    # Bad PDDL raises PDDLParseError or DraftError: ``main`` prints it and exits 2.
    sys.stdout.write(draft_yaml(pddl, domain_id=args.id, example_problem=problem))
    return EXIT_OK


def _drafted(spec: DomainSpec) -> int:
    gloss = spec.glossary
    return (sum(t.drafted for t in gloss.types.values())
            + sum(p.drafted for p in gloss.predicates.values())
            + sum(a.drafted for a in gloss.actions.values()))


def _plural(count: int, noun: str) -> str:
    return f"{count} {noun}{'' if count == 1 else 's'}"


def _summary(spec: DomainSpec, templates: int, drafted_here: bool) -> str:
    model = spec.model
    marked = _drafted(spec)
    glossary = ("drafted here (no domain.yaml given)" if drafted_here
                else f"{marked} {'entry' if marked == 1 else 'entries'} marked drafted")
    example = (f"the worked example passes Level 1, solves with {spec.planner_config} and reads "
               "back as its extraction" if spec.has_example
               else "no worked example (prompts are zero-shot)")
    return (f"{spec.id} ({spec.title}): fine. {_plural(len(model.types) - 1, 'type')}, "
            f"{_plural(len(model.predicates), 'predicate')}, "
            f"{_plural(len(model.actions), 'action')}, "
            f"{_plural(len(model.constants), 'constant')}; glossary {glossary}; {example}; "
            f"{_plural(templates, 'template')} read back, none overlapping.")


def _report_problems(source: str, findings: list[Finding], as_json: bool,
                     spec: DomainSpec | None) -> int:
    if as_json:
        print(json.dumps({"ok": False, "id": spec.id if spec else None,
                          "problems": [{"where": f.where, "problem": f.problem}
                                       for f in findings]}, indent=2))
    else:
        for finding in findings:
            print(f"{source}: {finding}", file=sys.stderr)
        print(f"{source}: {_plural(len(findings), 'problem')} found", file=sys.stderr)
    return EXIT_NOT_FOUND


def cmd_domain_check(args: argparse.Namespace, settings: Settings) -> int:
    pddl = read_input(args.domain_file, "domain")
    source = args.yaml_file or args.domain_file
    try:
        yaml_text = (read_input(args.yaml_file, "domain.yaml") if args.yaml_file
                     else draft_yaml(pddl))
        spec = load_domain(pddl, yaml_text)
    except PlanningError as exc:
        # What the loader refuses stops the check: nothing further can be read.
        return _report_problems(source, [Finding("", str(exc))], args.json, None)
    report = check_domain(spec, time_limit_s=args.time_limit)
    if not report.ok:
        return _report_problems(source, list(report.findings), args.json, spec)
    if args.json:
        print(json.dumps({"ok": True, "id": spec.id, "problems": [],
                          "drafted": args.yaml_file is None,
                          "templates_read": report.templates_read}, indent=2))
    else:
        print(_summary(spec, report.templates_read, args.yaml_file is None))
    return EXIT_OK


def _client(args: argparse.Namespace) -> DuplexClient:
    url = args.url or os.environ.get("DUPLEX_URL") or DEFAULT_URL
    return DuplexClient(url, api_key=args.api_key or os.environ.get("DUPLEX_API_KEY"))


def _over_http(args: argparse.Namespace, call: Any) -> int:
    """Run ``call(client)``, print its answer; a refusal exits 1, no answer at all 2."""
    try:
        with _client(args) as client:
            answer = call(client)
    except DuplexError as exc:
        print(f"duplex: refused: {exc}", file=sys.stderr)
        return EXIT_NOT_FOUND
    except httpx.HTTPError as exc:
        raise CLIError(f"no answer from the server: {exc} (set --url or DUPLEX_URL)") from exc
    if isinstance(answer, str):
        sys.stdout.write(answer)
    elif args.json:
        print(json.dumps(answer, indent=2))
    else:
        drafted = sum(entry.get("drafted", False) for kind in ("types", "predicates", "actions")
                      for entry in answer[kind].values())
        print(f"{answer['id']} ({answer['title']}): version {answer['version']}; "
              f"{_plural(len(answer['predicates']), 'predicate')}, "
              f"{_plural(len(answer['actions']), 'action')}; "
              f"{drafted} glossary entries marked drafted")
    return EXIT_OK


def cmd_domain_add(args: argparse.Namespace, settings: Settings) -> int:
    pddl = read_input(args.domain_file, "domain")
    yaml_text = read_input(args.yaml_file, "domain.yaml") if args.yaml_file else None
    problem = read_input(args.problem, "problem") if args.problem else None
    if yaml_text is not None and problem is not None:
        raise CLIError("--problem drafts the worked example of a domain added without "
                       "domain.yaml; with one, write the example into its 'example'")
    return _over_http(args, lambda client: client.add_domain(
        pddl, yaml_text, id=args.id, example_problem=problem, public=args.public))


def _is_yaml(path: str, text: str) -> bool:
    """A domain.yaml by its suffix, else by its text (a PDDL file opens with a parenthesis)."""
    suffix = Path(path).suffix.lower()
    if suffix in YAML_SUFFIXES or suffix == ".pddl":
        return suffix in YAML_SUFFIXES
    code = [line.split(";", 1)[0].strip() for line in text.splitlines()]
    return not next((line for line in code if line), "").startswith("(")


def cmd_domain_update(args: argparse.Namespace, settings: Settings) -> int:
    texts: dict[str, str] = {}
    for path in args.files:
        text = read_input(path, "domain file")
        kind = "yaml" if _is_yaml(path, text) else "pddl"
        if kind in texts:
            raise CLIError(f"two {kind} files given ('{path}' is the second): give at most one "
                           "DOMAIN.pddl and one domain.yaml")
        texts[kind] = text
    if not texts:
        raise CLIError("give the new DOMAIN.pddl, the new domain.yaml, or both")
    return _over_http(args, lambda client: client.update_domain(
        args.domain_id, pddl=texts.get("pddl"), yaml=texts.get("yaml"),
        if_match=args.if_match))


def cmd_domain_get(args: argparse.Namespace, settings: Settings) -> int:
    if args.json:
        return _over_http(args, lambda client: client.domain(args.domain_id,
                                                             version=args.version))
    return _over_http(args, lambda client: client.domain_yaml(args.domain_id,
                                                              version=args.version))


def add_parsers(domain: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``duplex domain`` actions, on its subparsers."""
    d = domain.add_parser("draft", help="print a domain.yaml drafted from a domain PDDL")
    d.add_argument("domain_file", metavar="DOMAIN.pddl", help="the domain PDDL file")
    d.add_argument("--problem", metavar="P.pddl",
                   help="a problem PDDL to draft the worked example from (default: none)")
    d.add_argument("--id", help="the domain id (default: the PDDL's domain name)")
    d.set_defaults(func=cmd_domain_draft)

    d = domain.add_parser("check", help="check a domain's texts as registration does, and "
                          "read its worked example and templates back with the offline reader")
    d.add_argument("domain_file", metavar="DOMAIN.pddl", help="the domain PDDL file")
    d.add_argument("yaml_file", metavar="domain.yaml", nargs="?",
                   help="its glossary (default: the one `duplex domain draft` drafts)")
    d.add_argument("--time-limit", type=float, default=30.0,
                   help="planner seconds for the worked example (default 30)")
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_domain_check)

    for name, helped in (("add", "register a domain on a server (POST /v1/domains)"),
                         ("update", "make new texts a new version of a registered domain "
                          "(PUT /v1/domains/ID)"),
                         ("get", "print a domain's domain.yaml from a server")):
        d = domain.add_parser(name, help=helped)
        if name == "add":
            d.add_argument("domain_file", metavar="DOMAIN.pddl", help="the domain PDDL file")
            d.add_argument("yaml_file", metavar="domain.yaml", nargs="?",
                           help="its glossary (default: the server drafts one)")
            d.add_argument("--id", help="the domain id (default: the yaml's, or the PDDL's name)")
            d.add_argument("--problem", metavar="P.pddl",
                           help="without domain.yaml: a problem to draft the worked example from")
            d.add_argument("--public", action="store_true", help="visible to every tenant")
            d.set_defaults(func=cmd_domain_add)
        elif name == "update":
            d.add_argument("domain_id", metavar="ID", help="the registered domain's id")
            d.add_argument("files", metavar="FILE", nargs="*",
                           help="the new DOMAIN.pddl and/or domain.yaml (told apart by suffix, "
                           "else by content); the one left out stays as it is")
            d.add_argument("--if-match", type=int, metavar="N",
                           help="only if the newest version is N (else refused, 412)")
            d.set_defaults(func=cmd_domain_update)
        else:
            d.add_argument("domain_id", metavar="ID", help="the domain's id")
            d.add_argument("--version", type=int, metavar="N",
                           help="an earlier version of a registered domain")
            d.set_defaults(func=cmd_domain_get)
        d.add_argument("--url", help=f"the server (default $DUPLEX_URL, else {DEFAULT_URL})")
        d.add_argument("--api-key", help="an API key (default $DUPLEX_API_KEY)")
        d.add_argument("--json", action="store_true",
                       help="print the domain's whole detail as JSON")


