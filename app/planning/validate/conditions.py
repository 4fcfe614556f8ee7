"""The validator's world and conditions: objects and types, and conditions compiled to test a state."""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from fast_downward.translate import pddl as fd

from app.planning.model.errors import PlanningError

Fact = tuple[str, ...]
"""A ground atom as ``(predicate, arg, ...)``."""
State = frozenset[Fact]
Env = dict[str, str]
"""Variable bindings, ``?x`` → object name."""


# --- types and objects -----------------------------------------------------------------------


def type_names(type_name: Any) -> tuple[str, ...]:
    """Return the types a declared type allows: one name, or the members of ``(either ...)``."""
    if isinstance(type_name, list | tuple):
        return tuple(str(t) for t in type_name if t != "either")
    return (str(type_name),)


@dataclass(frozen=True)
class World:
    """The task's objects, their types, the initial state and the initial numeric values."""

    object_types: Mapping[str, str]
    """Object (or constant) → its declared type."""
    kinds: Mapping[str, frozenset[str]]
    """Object → its type and all supertypes (``object`` included)."""
    members: Mapping[str, tuple[str, ...]]
    """Type → the objects of that type or a subtype, in declaration order."""
    init: State
    numbers: Mapping[tuple[str, tuple[str, ...]], int]
    """Initial values of numeric functions, e.g. ``("road-length", ("a", "b"))`` → 7."""

    def objects_of(self, type_name: Any) -> tuple[str, ...]:
        names = type_names(type_name)
        if len(names) == 1:
            return self.members.get(names[0], ())
        wanted = set(names)
        return tuple(o for o, kinds in self.kinds.items() if kinds & wanted)


def build_world(task: Any) -> World:
    parents = {t.name: t.basetype_name for t in task.types}

    def ancestors(type_name: str) -> frozenset[str]:
        chain: list[str] = []
        current: str | None = type_name
        while current is not None and current not in chain:
            chain.append(current)
            current = parents.get(current)
        return frozenset((*chain, "object"))

    object_types = {o.name: str(o.type_name) for o in task.objects}
    kinds = {name: ancestors(type_name) for name, type_name in object_types.items()}
    members: dict[str, list[str]] = {}
    for name, object_kinds in kinds.items():
        for kind in object_kinds:
            members.setdefault(kind, []).append(name)
    init: set[Fact] = set()
    numbers: dict[tuple[str, tuple[str, ...]], int] = {}
    for item in task.init:
        if isinstance(item, fd.Assign):
            fluent = item.fluent
            numbers[(fluent.symbol, tuple(fluent.args))] = int(item.expression.value)
        elif isinstance(item, fd.Atom) and item.predicate != "=":
            init.add((item.predicate, *item.args))
    return World(
        object_types=object_types,
        kinds=kinds,
        members={t: tuple(objs) for t, objs in members.items()},
        init=frozenset(init),
        numbers=numbers,
    )


# --- conditions ------------------------------------------------------------------------------


def ground(args: tuple[str, ...], env: Env) -> tuple[str, ...]:
    return tuple(map(env.get, args, args))


class Condition:
    """A compiled condition: test a state, list what is unsatisfied, render as PDDL."""

    def holds(self, state: State, env: Env) -> bool:
        raise NotImplementedError

    def unsatisfied(self, state: State, env: Env) -> list[str]:
        """Return the ground literals that make this (failing) condition false."""
        return [self.render(env)]

    def render(self, env: Env) -> str:
        raise NotImplementedError


class _Constant(Condition):
    def __init__(self, value: bool) -> None:
        self.value = value

    def holds(self, state: State, env: Env) -> bool:
        return self.value

    def render(self, env: Env) -> str:
        # PDDL has no true/false literals: an empty conjunction is true, an empty disjunction false.
        return "(and)" if self.value else "(or)"


class _Literal(Condition):
    """An atom or its negation; ``=`` compares the objects, never the state."""

    def __init__(self, literal: Any) -> None:
        # (The translator refuses types used as unary predicates, so none reach here.)
        self.negated = bool(literal.negated)
        self.args: tuple[str, ...] = tuple(literal.args)
        self.predicate = str(literal.predicate)
        self.is_equality = self.predicate == "="

    def holds(self, state: State, env: Env) -> bool:
        args = ground(self.args, env)
        if self.is_equality:
            return (args[0] == args[1]) != self.negated
        return ((self.predicate, *args) in state) != self.negated

    def render(self, env: Env) -> str:
        atom = "(" + " ".join((self.predicate, *ground(self.args, env))) + ")"
        return f"(not {atom})" if self.negated else atom


class _Junction(Condition):
    def __init__(self, parts: Sequence[Condition], is_and: bool) -> None:
        self.parts = tuple(parts)
        self.is_and = is_and

    def holds(self, state: State, env: Env) -> bool:
        if self.is_and:
            return all(p.holds(state, env) for p in self.parts)
        return any(p.holds(state, env) for p in self.parts)

    def unsatisfied(self, state: State, env: Env) -> list[str]:
        if not self.is_and:
            # Any one disjunct would do: the person needs to see the whole choice.
            return [self.render(env)]
        found: list[str] = []
        for part in self.parts:
            if not part.holds(state, env):
                found.extend(part.unsatisfied(state, env))
        return found

    def render(self, env: Env) -> str:
        word = "and" if self.is_and else "or"
        return "(" + " ".join((word, *(p.render(env) for p in self.parts))) + ")"


class _Quantified(Condition):
    def __init__(self, condition: Any, body: Condition, world: World, is_forall: bool) -> None:
        self.variables = tuple(str(p.name) for p in condition.parameters)
        self.type_names = tuple(type_names(p.type_name) for p in condition.parameters)
        self.domains = tuple(world.objects_of(p.type_name) for p in condition.parameters)
        self.body = body
        self.is_forall = is_forall

    def _bindings(self, env: Env) -> Iterable[Env]:
        for values in itertools.product(*self.domains):
            inner = dict(env)
            inner.update(zip(self.variables, values, strict=True))
            yield inner

    def holds(self, state: State, env: Env) -> bool:
        if self.is_forall:
            return all(self.body.holds(state, inner) for inner in self._bindings(env))
        return any(self.body.holds(state, inner) for inner in self._bindings(env))

    def unsatisfied(self, state: State, env: Env) -> list[str]:
        if not self.is_forall:
            return [self.render(env)]
        found: list[str] = []
        for inner in self._bindings(env):
            if not self.body.holds(state, inner):
                found.extend(self.body.unsatisfied(state, inner))
        return found

    def render(self, env: Env) -> str:
        declared = " ".join(
            f"{v} - {t[0]}" if len(t) == 1 else f"{v} - (either {' '.join(t)})"
            for v, t in zip(self.variables, self.type_names, strict=True)
        )
        word = "forall" if self.is_forall else "exists"
        return f"({word} ({declared}) {self.body.render(env)})"


def compile_condition(condition: Any, world: World) -> Condition:
    """Compile a translator condition (already in negation normal form) into a ``Condition``."""
    if isinstance(condition, fd.Literal):
        return _Literal(condition)
    if isinstance(condition, fd.Truth):
        return _Constant(True)
    if isinstance(condition, fd.Falsity):
        return _Constant(False)
    if isinstance(condition, fd.Conjunction | fd.Disjunction):
        parts = [compile_condition(p, world) for p in condition.parts]
        return _Junction(parts, is_and=isinstance(condition, fd.Conjunction))
    if isinstance(condition, fd.UniversalCondition | fd.ExistentialCondition):
        body = compile_condition(condition.parts[0], world)
        is_forall = isinstance(condition, fd.UniversalCondition)
        return _Quantified(condition, body, world, is_forall=is_forall)
    raise PlanningError(f"the validator cannot evaluate the condition {condition!r}")


def dedupe(items: Iterable[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(items))
