"""``duplex domain draft``: a domain's glossary drafted from its PDDL, for review before it is
registered (``POST /v1/domains`` drafts the same yaml when it is sent the PDDL alone)."""

from __future__ import annotations

import argparse
import sys

from app.cli.common import EXIT_OK, read_input
from app.config import Settings
from app.planning.draft import draft_yaml


def cmd_domain_draft(args: argparse.Namespace, settings: Settings) -> int:
    pddl = read_input(args.domain_file, "domain")
    problem = read_input(args.problem, "problem") if args.problem else None
    # Bad PDDL raises PDDLParseError or DraftError: ``main`` prints it and exits 2.
    sys.stdout.write(draft_yaml(pddl, domain_id=args.id, example_problem=problem))
    return EXIT_OK
