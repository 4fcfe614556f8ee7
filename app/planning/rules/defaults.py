"""Step 7b of the rule extractor: facts that hold unless the text says otherwise (``defaults``).

A default is a sentence of the glossary ("every tile is clear", "robot1 has white paint") read
like the text's; each fact it states is about its first argument. The fact is left out where the
text already says something about that object with the same predicate, in the same part (initial
state or goal, either sign), or with one of the default's ``unless`` predicates in any argument
("robot1 is at tile_4-1": tile_4-1 is not defaulted clear). What a default adds is reported in an
info diagnostic, so an extraction says where each such fact came from.
"""

from __future__ import annotations

from collections.abc import Iterable

from app.planning.domains.glossary import DefaultGloss
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Fact
from app.planning.rules.object_types import fits
from app.planning.rules.objects import diagnostic
from app.planning.rules.settling import Chosen
from app.planning.rules.stated import TaskView, Unread, added_facts, read_stated

_Said = dict[tuple[bool, str], tuple[set[str], set[str]]]
"""(goal part, predicate) → the objects the text says something of: as the first argument,
and in any argument."""


def _said(task: TaskView, chosen: Iterable[Chosen], facts: Iterable[tuple[bool, Fact]]) -> _Said:
    """What the text says of which objects; a type noun may mean any object of its type."""
    said: _Said = {}
    for reading in chosen:
        for match, slots in zip(reading.matches, reading.slots, strict=True):
            first, anywhere = said.setdefault((reading.sentence.goal, match.predicate), (set(), set()))
            for position, items in enumerate(slots):
                for item in items:
                    named = {item.name} if item.name is not None else {
                        o for o in task.objects.order
                        if item.type_name is not None
                        and fits(task.model, task.types[o], (item.type_name,))
                    }
                    anywhere.update(named)
                    if position == 0:
                        first.update(named)
            if not slots:
                first.add("")
    for goal, fact in facts:
        first, anywhere = said.setdefault((goal, fact.predicate), (set(), set()))
        first.add(fact.args[0] if fact.args else "")
        anywhere.update(fact.args)
    return said


def _cancelled(fact: Fact, default: DefaultGloss, said: _Said) -> bool:
    subject = fact.args[0] if fact.args else ""
    if subject in said.get((default.goal, fact.predicate), (set(), set()))[0]:
        return True
    return any(subject in said.get((default.goal, p), (set(), set()))[1] for p in default.unless)


def default_facts(
    defaults: tuple[DefaultGloss, ...], task: TaskView, chosen: list[Chosen],
    init: list[Fact], goal: list[Fact], diagnostics: list[Diagnostic],
) -> tuple[list[Fact], list[Fact]]:
    """The initial and goal facts the defaults add to what the text states."""
    said = _said(task, chosen, [*((False, f) for f in init), *((True, f) for f in goal)])
    added: tuple[list[Fact], list[Fact]] = ([], [])
    for default in defaults:
        try:
            facts = read_stated(task, default.states, goal=default.goal)
        except Unread:
            diagnostics.append(
                diagnostic("unread_glossary_sentence", f"the default '{default.states}' reads as "
                           "no single fact; it is not applied", Severity.WARNING, default.states)
            )
            continue
        target = added[1] if default.goal else added[0]
        have = set(goal if default.goal else init) | set(target)
        facts = [f for f in dict.fromkeys(facts) if f not in have and not _cancelled(f, default, said)]
        if facts:
            target.extend(facts)
            diagnostics.append(added_facts(
                "defaulted_fact", f"'{default.states}' holds unless the text says otherwise",
                facts))
    return added
