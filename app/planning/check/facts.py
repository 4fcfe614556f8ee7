"""Level-1 checks of the facts: declared predicates, one object per argument, the right arity
and argument types, no negated or derived initial facts, a goal that asks for something
consistent."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from app.planning.check.context import SHOWN_CHARS, CheckContext, excerpt, glued
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Fact


def check_facts(ctx: CheckContext, facts: Iterable[Fact], section: str) -> list[Fact]:
    """The facts of ``section`` with resolved predicates and safe names, each once."""
    seen: set[Fact] = set()
    result: list[Fact] = []
    for fact in facts:
        name, fuzzy = ctx.predicates.resolve(fact.predicate)
        if name is None:
            ctx.note(
                "unknown_predicate",
                f"{section}: '{fact.predicate}' is not a predicate of this domain; fact dropped",
                Severity.ERROR, str(fact),
            )
            ctx.drop(section)
            continue
        if fuzzy:
            ctx.note(
                "predicate_normalised", f"'{fact.predicate}' read as predicate '{name}'",
                Severity.INFO, name,
            )
        if bad := next((a for a in fact.args if glued(a)), None):
            ctx.note(
                "glued_argument",
                f"{section}: {name} has the argument {excerpt(bad)}, which is not one object "
                "name (separators, quotes, brackets or spaces inside); fact dropped: give "
                "each object its own argument", Severity.ERROR, bad[:SHOWN_CHARS],
            )
            ctx.drop(section)
            continue
        args = tuple(ctx.object_name(a) for a in fact.args)
        arity = ctx.model.predicates[name].arity
        if len(args) != arity:
            ctx.note(
                "wrong_arity",
                f"{section}: '{name}' takes {arity} argument(s), got {len(args)}; fact dropped",
                Severity.ERROR, str(Fact(name, args, fact.negated)),
            )
            ctx.drop(section)
            continue
        fixed = Fact(name, args, fact.negated)
        if section == "init" and fixed.negated:
            ctx.note(
                "negated_init",
                f"init: {fixed} dropped: the initial state lists only true facts "
                "(closed world)", Severity.WARNING, str(fixed),
            )
            continue
        if section == "init" and name in ctx.model.derived:
            ctx.note(
                "derived_init",
                f"init: {fixed} dropped: '{name}' is a derived predicate (:derived), computed "
                "from the other facts in every state; a task cannot set it", Severity.WARNING,
                str(fixed),
            )
            continue
        if fixed in seen:
            ctx.note("duplicate_fact", f"{section}: {fixed} listed twice", Severity.INFO,
                     str(fixed))
            continue
        seen.add(fixed)
        result.append(fixed)
    return result


def check_args(
    ctx: CheckContext, objects: Mapping[str, str], facts: list[Fact], section: str
) -> list[Fact]:
    """The facts whose every argument is a declared object of an allowed type; the rest dropped."""
    kept: list[Fact] = []
    for fact in facts:
        sig = ctx.model.predicates[fact.predicate]
        bad = None
        for arg, allowed in zip(fact.args, sig.arg_types, strict=True):
            type_ = ctx.model.constants.get(arg) or objects.get(arg)
            if type_ is None:
                bad = f"'{arg}' is not a declared object"
            elif not ctx.model.is_subtype(type_, allowed):
                bad = f"'{arg}' is a {type_}, but '{fact.predicate}' expects {' or '.join(allowed)}"
            if bad:
                break
        if bad:
            ctx.note("argument_type_mismatch", f"{section}: {fact} dropped: {bad}",
                     Severity.ERROR, str(fact))
            ctx.drop(section)
            continue
        kept.append(fact)
    return kept


def check_goal(ctx: CheckContext, init: list[Fact], goal: list[Fact]) -> None:
    if not goal:
        ctx.note("empty_goal", "the extraction has no goal facts", Severity.ERROR)
        return
    positive = {f.atom() for f in goal if not f.negated}
    for fact in goal:
        if fact.negated and fact.atom() in positive:
            ctx.note("contradictory_goal", f"the goal asks for {fact.atom()} and its negation",
                     Severity.ERROR, str(fact.atom()))
