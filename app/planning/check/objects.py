"""Level-1 checks of the objects: one name each, a declared (or surely inferred) type, no
constant redeclared, no object that only facts name."""

from __future__ import annotations

from collections.abc import Iterable

from app.planning.check.context import SHOWN_CHARS, CheckContext, excerpt, glued
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Fact, ObjectDecl
from app.planning.model.pddl import ArgTypes


def check_objects(
    ctx: CheckContext, declared: Iterable[ObjectDecl], facts: list[Fact]
) -> dict[str, str]:
    """The declared objects kept, name → type; an object only ``facts`` use is reported."""
    uses = _positions(ctx, facts)
    objects: dict[str, str] = {}
    for decl in declared:
        if glued(decl.name):
            ctx.note(
                "glued_object_name",
                f"the object name {excerpt(decl.name)} is not one name (separators, quotes, "
                "brackets or spaces inside); declaration dropped", Severity.ERROR,
                decl.name[:SHOWN_CHARS],
            )
            continue
        name = ctx.object_name(decl.name)
        if name in ctx.constants:
            ctx.note(
                "constant_redeclared",
                f"'{name}' is a constant of the domain and must not be declared as an object; "
                "declaration dropped", Severity.INFO, name,
            )
            continue
        type_ = (
            _resolve_type(ctx, decl.type, name, uses.get(name, []))
            if decl.type is not None else None
        )
        if type_ is None and decl.type is None:
            type_ = _infer_type(ctx, uses.get(name, []))
            if type_ is None:
                ctx.note(
                    "type_missing",
                    f"object '{name}' has no type and none can be inferred from its facts",
                    Severity.ERROR, name,
                )
                continue
            ctx.inferred.setdefault(type_, []).append(name)
        if type_ is None:
            continue
        if name in objects and objects[name] != type_:
            kept = _more_specific(ctx, objects[name], type_)
            if kept is None:
                ctx.note(
                    "conflicting_types",
                    f"'{name}' declared both '{objects[name]}' and '{type_}'",
                    Severity.ERROR, name,
                )
                continue
            objects[name] = kept
            ctx.note("duplicate_object", f"'{name}' declared twice; kept type '{kept}'",
                     Severity.INFO, name)
            continue
        if name in objects:
            ctx.note("duplicate_object", f"'{name}' declared twice", Severity.INFO, name)
            continue
        objects[name] = type_
    for name in sorted(set(uses) - set(objects) - ctx.constants):
        # Never declared on the extractor's behalf: a name only facts use is as likely a
        # misspelling or an invention as a forgotten declaration.
        inferred = _infer_type(ctx, uses[name])
        hint = f" (its facts fit type '{inferred}')" if inferred is not None else ""
        ctx.note(
            "undeclared_object",
            f"'{name}' is used in facts but not declared as an object{hint}; declare it "
            "in 'objects' if the task names it", Severity.ERROR, name,
        )
    return objects


def note_inferred(ctx: CheckContext) -> None:
    # One diagnostic per type, not per object: a scene graph can leave hundreds untyped.
    for type_, names in sorted(ctx.inferred.items()):
        shown = ", ".join(f"'{n}'" for n in names[:10])
        more = f" and {len(names) - 10} more" if len(names) > 10 else ""
        ctx.note("type_inferred",
                 f"{shown}{more} typed '{type_}' from the facts that use them",
                 Severity.INFO, *names)


def _positions(ctx: CheckContext, facts: Iterable[Fact]) -> dict[str, list[ArgTypes]]:
    positions: dict[str, list[ArgTypes]] = {}
    for fact in facts:
        sig = ctx.model.predicates[fact.predicate]
        for arg, allowed in zip(fact.args, sig.arg_types, strict=True):
            positions.setdefault(arg, []).append(allowed)
    return positions


def _infer_type(ctx: CheckContext, uses: list[ArgTypes]) -> str | None:
    candidates = [
        t for t in ctx.model.types if all(ctx.model.is_subtype(t, allowed) for allowed in uses)
    ]
    if not candidates:
        return None
    # The most general candidate that still fits every use: a subtype would be a guess.
    general = [
        c for c in candidates
        if not any(o != c and o in ctx.model.ancestors(c) for o in candidates)
    ]
    return general[0] if len(general) == 1 else None


def _resolve_type(ctx: CheckContext, raw: str, name: str, uses: list[ArgTypes]) -> str | None:
    resolved, fuzzy = ctx.types.resolve(raw)
    if resolved is not None:
        if fuzzy:
            ctx.note("type_normalised", f"type '{raw}' read as '{resolved}'", Severity.INFO,
                     name)
        return resolved
    inferred = _infer_type(ctx, uses) if uses else None
    if inferred is not None:
        ctx.note(
            "unknown_type_inferred",
            f"'{raw}' is not a type of this domain; '{name}' typed '{inferred}' from the facts "
            "that use it", Severity.WARNING, name,
        )
        return inferred
    ctx.note("unknown_type", f"'{raw}' is not a type of this domain (object '{name}')",
             Severity.ERROR, name)
    return None


def _more_specific(ctx: CheckContext, a: str, b: str) -> str | None:
    if a in ctx.model.ancestors(b):
        return b
    if b in ctx.model.ancestors(a):
        return a
    return None
