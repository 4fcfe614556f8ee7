"""Level-1 checks of the numeric facts (action costs): known functions with the right arity,
declared objects of the right types, whole non-negative values stated once, and a value for
every function an action's cost reads (the planner drops each ground action whose cost is
unset, so a task without one is "unsolvable" for no reason the text gives)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

from app.planning.check.context import CheckContext, NameResolver
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Fact, Number
from app.planning.model.pddl_models import CostUse

_LISTED = 8


def check_numbers(ctx: CheckContext, objects: Mapping[str, str], init: list[Fact],
                  numbers: Iterable[Number]) -> list[Number]:
    """The numbers kept, with resolved functions and safe names; the rest dropped with an error."""
    functions = NameResolver(ctx.model.function_sigs)
    kept: dict[tuple[str, tuple[str, ...]], Number] = {}
    contradicted: set[tuple[str, tuple[str, ...]]] = set()
    for number in numbers:
        name, _fuzzy = functions.resolve(number.function)
        if name is None:
            known = ", ".join(sorted(ctx.model.function_sigs)) or "none"
            ctx.note("unknown_function", f"numbers: '{number.function}' is not a numeric "
                     f"function of this domain (its functions: {known}); value dropped",
                     Severity.ERROR, str(number))
            continue
        fixed = Number(name, tuple(ctx.object_name(a) for a in number.args), number.value)
        problem = _problem(ctx, objects, fixed)
        if problem is not None:
            ctx.note("invalid_number", f"numbers: {fixed} dropped: {problem}", Severity.ERROR,
                     str(fixed))
            continue
        key = (fixed.function, fixed.args)
        earlier = kept.get(key)
        if key in contradicted or (earlier is not None and earlier.value != fixed.value):
            ctx.note("contradictory_number", f"numbers: {fixed} contradicts another value of "
                     f"({' '.join(key[0:1] + key[1])}); every value of it dropped",
                     Severity.ERROR, str(fixed))
            contradicted.add(key)
            kept.pop(key, None)
            continue
        if earlier is not None:
            ctx.note("duplicate_number", f"numbers: {fixed} listed twice", Severity.INFO,
                     str(fixed))
            continue
        kept[key] = fixed
    _check_costs(ctx, init, kept)
    return list(kept.values())


def _problem(ctx: CheckContext, objects: Mapping[str, str], number: Number) -> str | None:
    """Why the number cannot be kept, or None."""
    sig = ctx.model.function_sigs[number.function]
    if len(number.args) != sig.arity:
        return f"'{number.function}' takes {sig.arity} argument(s), got {len(number.args)}"
    for arg, allowed in zip(number.args, sig.arg_types, strict=True):
        type_ = ctx.model.constants.get(arg) or objects.get(arg)
        if type_ is None:
            return f"'{arg}' is not a declared object"
        if not ctx.model.is_subtype(type_, allowed):
            return f"'{arg}' is a {type_}, but '{number.function}' expects {' or '.join(allowed)}"
    if not math.isfinite(number.value) or number.value < 0:
        return "a cost is a finite number of at least 0"
    if not number.value.is_integer():
        return "the planner's action costs are whole numbers (round it, or scale every cost)"
    return None


def _check_costs(ctx: CheckContext, init: list[Fact],
                 kept: Mapping[tuple[str, tuple[str, ...]], Number]) -> None:
    """An error for a cost function with no value at all; a warning for each ground action a
    static precondition makes possible whose cost is unset (the planner will not use it)."""
    given = {n.function for n in kept.values()}
    by_function: dict[str, list[CostUse]] = {}
    for use in ctx.model.cost_uses:
        by_function.setdefault(use.function, []).append(use)
    for function, uses in sorted(by_function.items()):
        if function not in given:
            actions = ", ".join(sorted({u.action for u in uses}))
            ctx.note("missing_numbers", f"numbers: no value of '{function}' is given, which the "
                     f"cost of {actions} reads: the planner drops every such action; state "
                     f"each {function} the task has", Severity.ERROR, function)
            continue
        unset = sorted({(use.action, args) for use in uses for args in _needed(use, init)
                        if (function, args) not in kept})
        if unset:
            shown = ", ".join(f"({a} ...) needs ({function} {' '.join(args)})"
                              for a, args in unset[:_LISTED])
            more = f" and {len(unset) - _LISTED} more" if len(unset) > _LISTED else ""
            ctx.note("unset_cost", f"numbers: the planner will not use these actions, whose "
                     f"cost is unset: {shown}{more}", Severity.WARNING, function)


def _needed(use: CostUse, init: list[Fact]) -> set[tuple[str, ...]]:
    """The function arguments that the initial facts of ``use``'s guards call for."""
    needed: set[tuple[str, ...]] = set()
    for guard in use.guards:
        for fact in init:
            if fact.predicate != guard.predicate or len(fact.args) != len(guard.args):
                continue
            binding: dict[str, str] = {}
            if all(binding.setdefault(v, a) == a if v.startswith("?") else v == a
                   for v, a in zip(guard.args, fact.args, strict=True)):
                needed.add(tuple(binding.get(a, a) for a in use.args))
    return needed
