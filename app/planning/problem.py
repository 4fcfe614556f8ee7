"""Resolve what a client names as a domain (an id or PDDL text) and prepare its problem text.

Shared by the CLI and the HTTP API, so both follow the same rule: when the client chose the
domain by id, the problem's ``(:domain ...)`` is rewritten to it with a warning diagnostic; when
it sent both texts, a mismatch is a clear error naming both names.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.planning.domains.spec import DEFAULT_CONFIG, DomainSpec
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.errors import DomainMismatchError, PlanningError
from app.planning.model.pddl import (
    parse_domain,
    parse_task,
    problem_domain_name,
    rename_problem_domain,
)


class UnknownDomainError(PlanningError):
    """No domain with that id (or alias) is known."""

    code = "unknown_domain"


@dataclass(frozen=True)
class PreparedProblem:
    domain_text: str
    problem_text: str
    default_config: str
    diagnostics: tuple[Diagnostic, ...]
    domain_id: str | None


def prepare(
    *, spec: DomainSpec | None, domain_text: str | None, problem_text: str,
) -> PreparedProblem:
    """Return the texts to hand to the planner, for a domain chosen by id (``spec``, already
    resolved by the caller) or sent as text, parsed. Raises ``UnknownDomainError``,
    ``DomainMismatchError`` or ``PDDLParseError``."""
    prepared = prepare_texts(spec=spec, domain_text=domain_text, problem_text=problem_text)
    check_prepared(prepared)
    return prepared


def prepare_texts(
    *, spec: DomainSpec | None, domain_text: str | None, problem_text: str,
) -> PreparedProblem:
    """``prepare`` without the parse (``check_prepared``), which can then run beside the
    planner: a regular expression's work on the problem text. Raises ``UnknownDomainError``."""
    if domain_text is not None:
        return PreparedProblem(domain_text, problem_text, DEFAULT_CONFIG, (), None)
    if spec is None:
        raise UnknownDomainError("name a known domain id or send the domain PDDL")
    name = spec.model.name
    diagnostics: tuple[Diagnostic, ...] = ()
    declared = problem_domain_name(problem_text)
    if declared is not None and declared != name:
        problem_text = rename_problem_domain(problem_text, name)
        diagnostics = (
            Diagnostic(0, "domain_name_rewritten",
                       f"the problem's (:domain {declared}) was rewritten to (:domain {name})",
                       Severity.WARNING, (declared, name)),
        )
    return PreparedProblem(spec.pddl_text, problem_text, spec.planner_config, diagnostics, spec.id)


def check_prepared(prepared: PreparedProblem) -> None:
    """Parse what ``prepare_texts`` gave, as the planner will: malformed or hostile text is the
    client's error (422), not a planner failure. Raises ``DomainMismatchError`` (texts sent
    with different domain names) or ``PDDLParseError``."""
    if prepared.domain_id is None:
        model = parse_domain(prepared.domain_text)
        declared = problem_domain_name(prepared.problem_text)
        if declared is not None and declared != model.name:
            raise DomainMismatchError(
                f"the problem declares (:domain {declared}) but the domain is named "
                f"'{model.name}'; make them agree"
            )
    parse_task(prepared.domain_text, prepared.problem_text)
