"""Step 6 of the rule extractor: a settled reading grounded into facts; quantified slots range
over their objects ("the robots' grippers"), two plural slots of one size pair up in order."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Fact
from app.planning.model.pddl import DomainModel
from app.planning.rules.object_types import fits
from app.planning.rules.objects import TaskObjects, diagnostic
from app.planning.rules.reader import Slots
from app.planning.rules.settling import Chosen


def _expand(
    chosen: Chosen, objects: list[str], types: Mapping[str, str], model: DomainModel,
    parts: _OwnedParts, members_of: Mapping[str, tuple[str, ...]], diagnostics: list[Diagnostic],
) -> list[Fact]:
    """Ground a chosen reading into facts: lists give one fact each, type nouns range over."""
    facts: list[Fact] = []
    told: set[str] = set()  # type nouns reported as naming no object: once a reading
    for match, slots in zip(chosen.matches, chosen.slots, strict=True):
        signature = model.predicates[match.predicate].arg_types
        choices: list[list[tuple[str, bool]]] = []
        for allowed, items in zip(signature, slots, strict=True):
            options: list[tuple[str, bool]] = []
            for item in items:
                if item.name is not None:
                    options.append((item.name, False))
                    continue
                assert item.type_name is not None
                # A counted phrase ("the intact tyres") ranges over the objects counted under it.
                pool = members_of.get(item.word, objects)
                members = [
                    o for o in pool
                    if fits(model, types[o], (item.type_name,)) and fits(model, types[o], allowed)
                ]
                if item.every and not members:
                    # "Both hands are empty" where the task names no hand: nothing to say it of.
                    if item.type_name in told:
                        continue
                    told.add(item.type_name)
                    diagnostics.append(
                        diagnostic("no_objects_for_noun", f"'{chosen.sentence.text}' speaks of "
                                   f"every {item.type_name} but the task names none",
                                   Severity.WARNING, chosen.sentence.text)
                    )
                    continue
                if not item.every and len(members) != 1:
                    diagnostics.append(
                        diagnostic("unresolved_reference", f"'{chosen.sentence.text}': 'the "
                                   f"{item.type_name}' should name one object but {len(members)} "
                                   "fit", Severity.WARNING, chosen.sentence.text)
                    )
                    return []
                options.extend((o, True) for o in members)
            choices.append(options)
        for combo in _combinations(slots, choices, parts):
            facts.append(Fact(match.predicate, tuple(n for n, _ in combo), match.negated))
    return facts


_ArgOption = tuple[str, bool]
"""An argument option: the object's name, and whether a type noun ranging over it gave it."""


@dataclass(frozen=True)
class _OwnedParts:
    """The implied parts of the text's owners ("each robot has a left gripper"), indexed."""

    mine: Mapping[str, frozenset[str]]
    """Owner → its parts."""
    owners_of: Mapping[str, frozenset[str]]
    """Part → its owners."""
    every: frozenset[str]
    """Every owner's parts together."""

    @classmethod
    def of(cls, parts: Mapping[str, list[str]]) -> _OwnedParts:
        owners_of: dict[str, set[str]] = {}
        for owner, names in parts.items():
            for name in names:
                owners_of.setdefault(name, set()).add(owner)
        return cls({o: frozenset(n) for o, n in parts.items()},
                   {p: frozenset(o) for p, o in owners_of.items()},
                   frozenset(owners_of))


def _combinations(
    slots: Slots, choices: list[list[_ArgOption]], parts: _OwnedParts,
) -> list[tuple[_ArgOption, ...]]:
    """Every combination of the slots' options that pairs parts with their owners
    (``_pairs_with_owner``); plural nouns of equal size pair up in order.

    "The nuts are tight on the hubs" says each nut is on its own hub, not on every hub: slots
    that each hold one plural type noun ranging over the same number (more than one) of objects
    are read respectively, the i-th with the i-th.
    """
    ranging = [
        i for i, items in enumerate(slots)
        if len(items) == 1 and items[0].type_name is not None and items[0].every
    ]
    sizes = {len(choices[i]) for i in ranging}
    if len(ranging) < 2 or len(sizes) != 1 or sizes == {1}:
        return _owned_product(choices, parts)
    others = [i for i in range(len(choices)) if i not in ranging]
    found: list[tuple[_ArgOption, ...]] = []
    for k in range(len(choices[ranging[0]])):
        for rest in itertools.product(*(choices[i] for i in others)):
            fixed = {i: choices[i][k] for i in ranging} | dict(zip(others, rest, strict=True))
            combo = tuple(fixed[i] for i in range(len(choices)))
            if _pairs_with_owner(combo, parts):
                found.append(combo)
    return found


def _pairs_with_owner(combo: tuple[_ArgOption, ...], parts: _OwnedParts) -> bool:
    """A part a type noun ranges over goes with its own owner only ("the robots' grippers")."""
    for owner, _ in combo:
        mine = parts.mine.get(owner)
        if mine is None:
            continue
        for name, quantified in combo:
            if quantified and name in parts.every and name not in mine:
                return False
    return True


def _owned_product(choices: list[list[_ArgOption]], parts: _OwnedParts) -> list[tuple[_ArgOption, ...]]:
    """``itertools.product(*choices)`` less what ``_pairs_with_owner`` refuses, in the same order.

    Built slot by slot, trying for each combination so far only the options that can still
    pair: "the robots' grippers" of n robots tries each robot's own grippers, not all 2n (which
    made a text naming many robots quadratic)."""
    if not parts.mine:
        return list(itertools.product(*choices))
    mine, owners_of, all_parts = parts.mine, parts.owners_of, parts.every
    # Per slot, the positions of its options by what they are: an owner, a part a type noun
    # ranged over, or neither (always tried).
    plain: list[list[int]] = []
    as_owner: list[dict[str, list[int]]] = []
    as_part: list[dict[str, list[int]]] = []
    for options in choices:
        plain.append([])
        as_owner.append({})
        as_part.append({})
        for position, (name, quantified) in enumerate(options):
            of_owner, of_part = name in mine, quantified and name in all_parts
            if of_owner:
                as_owner[-1].setdefault(name, []).append(position)
            if of_part:
                as_part[-1].setdefault(name, []).append(position)
            if not (of_owner or of_part):
                plain[-1].append(position)
    found: list[tuple[_ArgOption, ...]] = []

    def grow(slot: int, combo: tuple[_ArgOption, ...], owners: tuple[str, ...],
             owned: frozenset[str] | None, quantified: tuple[str, ...]) -> None:
        if slot == len(choices):
            found.append(combo)
            return
        tried = list(plain[slot])
        # Necessary conditions only (a superset of what pairs); the exact test follows.
        for name in (owned if owned is not None else as_part[slot]):
            tried.extend(as_part[slot].get(name, ()))
        for name in (owners_of.get(quantified[0], ()) if quantified else as_owner[slot]):
            tried.extend(as_owner[slot].get(name, ()))
        for position in sorted(set(tried)):
            name, ranged = choices[slot][position]
            is_owner, is_part = name in mine, ranged and name in all_parts
            now_owners = (*owners, name) if is_owner else owners
            now_parts = (*quantified, name) if is_part else quantified
            if is_owner and any(p not in mine[name] for p in now_parts):
                continue
            if is_part and any(name not in mine[o] for o in now_owners):
                continue
            now_owned = owned
            if is_owner:
                now_owned = mine[name] if owned is None else owned & mine[name]
            grow(slot + 1, (*combo, (name, ranged)), now_owners, now_owned, now_parts)

    grow(0, (), (), None, ())
    return found


def expand_facts(
    model: DomainModel, objects: TaskObjects, types: Mapping[str, str], chosen: list[Chosen],
    parts: Mapping[str, list[str]], diagnostics: list[Diagnostic],
    by_sentence: dict[int, list[Fact]] | None = None,
) -> tuple[list[Fact], list[Fact]]:
    """The initial and goal facts of the chosen readings, each once, in text order; ``parts``
    is each owner's implied parts; ``by_sentence`` gains each sentence's facts (by index)."""
    in_scope = list(objects.order) + sorted(c for c in model.constants if c not in types)
    init: list[Fact] = []
    goal: list[Fact] = []
    # The facts already in init / goal: a membership test on the lists was quadratic.
    stated: tuple[set[Fact], set[Fact]] = (set(), set())
    # Built once, not per reading: each is as large as the text's objects.
    all_types = {**types, **model.constants}
    indexed = _OwnedParts.of(parts)
    for reading in chosen:
        for fact in _expand(reading, in_scope, all_types, model, indexed, objects.members,
                           diagnostics):
            target, seen = (goal, stated[1]) if reading.sentence.goal else (init, stated[0])
            if fact.negated and not reading.sentence.goal:
                diagnostics.append(
                    diagnostic("negated_initial_fact", f"{fact} in the initial state is implied "
                               "by the closed world and is dropped", Severity.INFO, str(fact))
                )
                continue
            if by_sentence is not None:
                by_sentence.setdefault(reading.sentence.index, []).append(fact)
            if fact not in seen:
                seen.add(fact)
                target.append(fact)
    return init, goal
