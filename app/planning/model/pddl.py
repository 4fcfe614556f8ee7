"""Parse PDDL with Fast Downward's own translator parser into our frozen models.

The translator's objects are mutable and untyped; we keep them inside ``ParsedTask`` for the
validator and the diagnostics, and expose frozen summaries (``DomainModel``, ``ProblemModel``)
to everything else (``pddl_models``, re-exported here).
"""

from __future__ import annotations

import io
import logging
import re
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from fast_downward.translate import options as fd_options
from fast_downward.translate import pddl as fd_pddl
from fast_downward.translate.pddl_parser import lisp_parser
from fast_downward.translate.pddl_parser import parsing_functions as fd_parsing
from fast_downward.translate.pddl_parser.parse_error import ParseError

from app.planning.model.errors import (
    DomainMismatchError,
    PDDLParseError,
    UnsupportedRequirementError,
)
from app.planning.model.pddl_models import (
    ActionSig,
    ArgTypes,
    Atom,
    CostUse,
    DomainModel,
    Literal,
    ParsedTask,
    PredicateSig,
    ProblemModel,
)
from app.planning.model.text_cache import TextCache

log = logging.getLogger("duplex.pddl")


def _parser_warning(message: str) -> None:
    """The translator's parser prints its warnings (an initial atom stated twice) on stderr and
    keeps every one in a set forever: here they go to the debug log, so a CLI's output and a
    long-running service's memory stay their own."""
    log.debug("PDDL parser: %s", message)


fd_parsing.print_warning = _parser_warning  # the name its parsing functions call


__all__ = [
    "MAX_NESTING", "MAX_PDDL_CHARS", "PARSED_DOMAINS", "SUPPORTED_REQUIREMENTS", "ActionSig",
    "ArgTypes", "Atom", "DomainModel", "Literal", "ParsedTask", "PredicateSig", "ProblemModel",
    "parse_domain", "parse_task", "problem_domain_name", "rename_problem_domain",
]

# The translator reads a handful of global options while parsing (``keep_no_ops``); they must
# exist before the first parse. Setting the defaults is idempotent and parse-only.
if fd_options.options is None:
    fd_options.set_options(["domain.pddl", "problem.pddl"])

# Texts beyond this are refused before parsing: a recursive-descent parser on hostile input
# would otherwise exhaust the stack or the memory of the service.
MAX_PDDL_CHARS = 2_000_000
MAX_NESTING = 200


def _nesting_depth(text: str) -> int:
    depth = best = 0
    for ch in text:
        if ch == "(":
            depth += 1
            best = max(best, depth)
        elif ch == ")":
            depth -= 1
    return best


def _lisp(text: str, what: str) -> list[Any]:
    if len(text) > MAX_PDDL_CHARS:
        raise PDDLParseError(f"{what} is {len(text)} characters; the limit is {MAX_PDDL_CHARS}")
    if _nesting_depth(text) > MAX_NESTING:
        raise PDDLParseError(f"{what} nests parentheses deeper than {MAX_NESTING} levels")
    try:
        result = lisp_parser.parse_nested_list(io.StringIO(text))
    except ParseError as exc:
        raise PDDLParseError(f"could not parse {what}: {_clean(str(exc))}") from exc
    except StopIteration as exc:
        raise PDDLParseError(f"could not parse {what}: the text is empty") from exc
    return list(result)


SUPPORTED_REQUIREMENTS = frozenset(fd_pddl.tasks.REQUIREMENT_LABELS)
"""What Fast Downward's translator reads (and the validator checks): classical PDDL with ADL,
derived predicates and action costs."""
_WHAT_IT_IS = {
    ":durative-actions": "temporal actions", ":duration-inequalities": "temporal actions",
    ":continuous-effects": "continuous change", ":timed-initial-literals": "timed facts",
    ":time": "time", ":fluents": "numeric state", ":numeric-fluents": "numeric state",
    ":object-fluents": "object-valued functions", ":preferences": "soft goals",
    ":constraints": "trajectory constraints",
}


def _check_requirements(lisp: list[Any], what: str) -> None:
    """Refuse requirements beyond ``SUPPORTED_REQUIREMENTS`` by name, before the translator
    refuses them in its own words. Raises ``UnsupportedRequirementError``."""
    declared = [str(label) for part in lisp if isinstance(part, list) and part
                and part[0] == ":requirements" for label in part[1:] if isinstance(label, str)]
    unsupported = tuple(dict.fromkeys(r for r in declared if r not in SUPPORTED_REQUIREMENTS))
    if not unsupported:
        return
    named = ", ".join(r + (f" ({_WHAT_IT_IS[r]})" if r in _WHAT_IT_IS else "")
                      for r in unsupported)
    raise UnsupportedRequirementError(
        f"{what} requires {named}, which the planner (Fast Downward, classical) and the plan "
        f"validator do not support; they support {', '.join(sorted(SUPPORTED_REQUIREMENTS))}: "
        "remove the requirement and what uses it, or plan this domain with a planner that "
        "supports it", unsupported)


def _clean(message: str) -> str:
    return re.sub(r"\s+", " ", message.replace("\t->", " > ")).strip()


def _arg_types(type_name: Any) -> ArgTypes:
    if isinstance(type_name, list | tuple):
        return tuple(str(t) for t in type_name if t != "either")
    return (str(type_name),)


def _required_atoms(condition: Any) -> list[Any]:
    """The positive atoms a precondition requires outright (its top conjunction's)."""
    parts = condition.parts if isinstance(condition, fd_pddl.Conjunction) else (condition,)
    return [p for p in parts if isinstance(p, fd_pddl.Atom)]


def _cost_uses(actions: Any, changed: frozenset[str]) -> tuple[CostUse, ...]:
    uses: list[CostUse] = []
    for action in actions:
        expression = getattr(action.cost, "expression", None)
        if not isinstance(expression, fd_pddl.PrimitiveNumericExpression):
            continue  # a constant cost, or none
        args = tuple(str(a) for a in expression.args)
        variables = {a for a in args if a.startswith("?")}
        guards = tuple(
            Atom(str(atom.predicate), tuple(str(a) for a in atom.args))
            for atom in _required_atoms(action.precondition)
            if variables and atom.predicate not in changed and atom.predicate != "="
            and variables <= {str(a) for a in atom.args})
        uses.append(CostUse(str(action.name), str(expression.symbol), args, guards))
    return tuple(uses)


def _domain_model(text: str, parts: tuple[Any, ...]) -> DomainModel:
    name, requirements, types, _type_dict, constants, predicates, _pd, functions, actions, axioms = (
        parts
    )
    changed = frozenset(
        {str(e.literal.predicate) for a in actions for e in a.effects}
        | {str(x.name) for x in axioms})
    return DomainModel(
        name=str(name),
        requirements=tuple(str(r) for r in requirements.requirements),
        types=MappingProxyType({t.name: t.basetype_name for t in types}),
        constants=MappingProxyType({c.name: str(c.type_name) for c in constants}),
        predicates=MappingProxyType(
            {
                p.name: PredicateSig(p.name, tuple(_arg_types(a.type_name) for a in p.arguments),
                                     tuple(str(a.name) for a in p.arguments))
                for p in predicates
                if p.name != "="
            }
        ),
        actions=MappingProxyType(
            {
                a.name: ActionSig(
                    a.name, tuple((p.name, _arg_types(p.type_name)) for p in a.parameters)
                )
                for a in actions
            }
        ),
        has_action_costs=any(f.name == "total-cost" for f in functions),
        text=text,
        changed=changed,
        functions=tuple(str(f.name) for f in functions if f.name != "total-cost"),
        derived=tuple(sorted({str(x.name) for x in axioms})),
        function_sigs=MappingProxyType({
            f.name: PredicateSig(f.name, tuple(_arg_types(a.type_name) for a in f.arguments),
                                 tuple(str(a.name) for a in f.arguments))
            for f in functions if f.name != "total-cost"
        }),
        cost_uses=_cost_uses(actions, changed),
    )


@dataclass(frozen=True)
class _ParsedDomain:
    model: DomainModel
    parts: tuple[Any, ...]
    """What the translator's ``parse_domain_pddl`` returned: name, requirements, types,
    type_dict, constants, predicates, predicate_dict, functions, actions, axioms."""


PARSED_DOMAINS: TextCache[_ParsedDomain] = TextCache(max_chars=4_000_000,
                                                      max_entry_chars=512_000)
"""Parsed domains by text. Bounded by text, not count: domains come inline with requests too
(up to the API's 1 MB), and each keeps its translator objects alive. A domain over 512 kB is
parsed anew each time."""


def _parsed_domain(text: str) -> _ParsedDomain:
    """Parse a domain once per text (``PARSED_DOMAINS``): every task of a domain shares its
    translator objects (read-only here; passes that change a task work on a deep copy). Errors
    are not cached."""
    return PARSED_DOMAINS.get(text, _parse_domain_text)


def _parse_domain_text(text: str) -> _ParsedDomain:
    lisp = _lisp(text, "the domain")
    _check_requirements(lisp, "the domain")
    context = fd_parsing.Context()
    try:
        parts = tuple(fd_parsing.parse_domain_pddl(context, lisp))
    except ParseError as exc:
        raise PDDLParseError(f"invalid domain: {_clean(str(exc))}") from exc
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, AssertionError) as exc:
        raise PDDLParseError(f"invalid domain: {type(exc).__name__}: {exc}") from exc
    except SystemExit as exc:
        # The translator exits the process on a function that is not a number: never let a
        # request's PDDL end the service.
        raise UnsupportedRequirementError(
            f"the domain uses object fluents ({_clean(str(exc.code))}), which the planner and "
            "the validator do not support: declare every function '- number'",
            (":object-fluents",)) from exc
    return _ParsedDomain(_domain_model(text, parts), parts)


def parse_domain(text: str) -> DomainModel:
    """Parse a domain text. Raises ``PDDLParseError`` with the translator's reason."""
    return _parsed_domain(text).model


def _fd_task(domain_parts: tuple[Any, ...], problem_lisp: list[Any]) -> Any:
    """The translator's task for a parsed domain and a problem's nested lists: the problem is
    parsed against the domain's types and predicates and checked the way the translator checks
    a task (duplicate objects or actions), with equality atoms for every object."""
    (domain_name, domain_requirements, types, type_dict, constants, predicates, predicate_dict,
     functions, actions, axioms) = domain_parts
    context = fd_parsing.Context()
    (problem_name, _problem_domain, problem_requirements, objects, init, goal,
     use_metric) = fd_parsing.parse_problem_pddl(context, problem_lisp, type_dict,
                                                 predicate_dict, {c.name for c in constants})
    objects = [*constants, *objects]
    fd_parsing.check_for_duplicates(context, [o.name for o in objects], "object")
    fd_parsing.check_for_duplicates(context, [a.name for a in actions], "action")
    requirements = fd_pddl.Requirements(sorted(
        {*domain_requirements.requirements, *problem_requirements.requirements}))
    init = [*init, *(fd_pddl.Atom("=", (o.name, o.name)) for o in objects)]
    # Lists of its own: the translator's normalisation appends to a task's predicates and
    # axioms (on deep copies here, but a shared cached list must never grow).
    return fd_pddl.Task(domain_name, problem_name, requirements, list(types), objects,
                        list(predicates), list(functions), init, goal, list(actions),
                        list(axioms), use_metric)


def problem_domain_name(text: str) -> str | None:
    """Return the ``(:domain NAME)`` a problem text declares, or None when it declares none."""
    match = re.search(r"\(\s*:domain\s+([^\s()]+)\s*\)", _strip_comments(text), re.IGNORECASE)
    return match.group(1).lower() if match else None


def _strip_comments(text: str) -> str:
    return "\n".join(line.split(";", 1)[0] for line in text.splitlines())


def rename_problem_domain(text: str, domain_name: str) -> str:
    """Return the problem text with its ``(:domain ...)`` replaced by ``domain_name``."""
    stripped = _strip_comments(text)
    return re.sub(
        r"\(\s*:domain\s+[^\s()]+\s*\)", f"(:domain {domain_name})", stripped, count=1,
        flags=re.IGNORECASE,
    )


def _literal_goal(condition: Any) -> tuple[Literal, ...] | None:
    if isinstance(condition, fd_pddl.Conjunction):
        literals: list[Literal] = []
        for part in condition.parts:
            sub = _literal_goal(part)
            if sub is None:
                return None
            literals.extend(sub)
        return tuple(literals)
    if isinstance(condition, fd_pddl.Truth):
        return ()
    if isinstance(condition, fd_pddl.Literal):
        atom = Atom(condition.predicate, tuple(str(a) for a in condition.args))
        return (Literal(atom, negated=condition.negated),)
    return None


_CONNECTIVES = ((fd_pddl.Disjunction, "or"), (fd_pddl.UniversalCondition, "forall"),
                (fd_pddl.ExistentialCondition, "exists"), (fd_pddl.Falsity, "false"))
"""The translator's goal parts beyond a conjunction of literals (it reads ``imply`` as ``or``)."""


def _goal_connectives(condition: Any) -> tuple[str, ...]:
    """Which connectives beyond ``and`` and ``not`` on an atom the goal uses, in PDDL's words."""
    found: list[str] = []
    stack = [condition]
    while stack:
        part = stack.pop()
        found.extend(word for kind, word in _CONNECTIVES if isinstance(part, kind))
        stack.extend(getattr(part, "parts", ()))
    return tuple(sorted(set(found)))


def parse_task(domain_text: str, problem_text: str) -> ParsedTask:
    """Parse a domain and a problem together, as the planner will see them.

    Raises ``PDDLParseError`` for malformed text and ``DomainMismatchError`` when the problem
    names another domain.
    """
    parsed_domain = _parsed_domain(domain_text)
    domain = parsed_domain.model
    declared = problem_domain_name(problem_text)
    if declared is not None and declared != domain.name:
        raise DomainMismatchError(
            f"the problem is for domain '{declared}' but the domain is named '{domain.name}'"
        )
    problem_lisp = _lisp(problem_text, "the problem")
    _check_requirements(problem_lisp, "the problem")
    try:
        fd_task = _fd_task(parsed_domain.parts, problem_lisp)
    except ParseError as exc:
        raise PDDLParseError(f"invalid problem: {_clean(str(exc))}") from exc
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, AssertionError) as exc:
        raise PDDLParseError(f"invalid problem: {type(exc).__name__}: {exc}") from exc
    except SystemExit as exc:  # as for the domain: the translator's exit is the input's error
        raise PDDLParseError(f"invalid problem: {_clean(str(exc.code))}") from exc
    constants = set(domain.constants)
    problem = ProblemModel(
        name=str(fd_task.problem_name),
        domain_name=str(fd_task.domain_name),
        objects=MappingProxyType(
            {o.name: str(o.type_name) for o in fd_task.objects if o.name not in constants}
        ),
        init=tuple(
            Atom(a.predicate, tuple(str(x) for x in a.args))
            for a in fd_task.init
            if isinstance(a, fd_pddl.Atom) and a.predicate != "="
        ),
        goal=_literal_goal(fd_task.goal),
        has_metric=bool(fd_task.use_min_cost_metric),
        numbers=tuple(
            (Atom(str(a.fluent.symbol), tuple(str(x) for x in a.fluent.args)),
             float(a.expression.value))
            for a in fd_task.init
            if isinstance(a, fd_pddl.Assign) and a.fluent.symbol != "total-cost"
        ),
        goal_connectives=_goal_connectives(fd_task.goal),
    )
    return ParsedTask(domain=domain, problem=problem, fd_task=fd_task)
