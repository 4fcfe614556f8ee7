"""Step 7a of the rule extractor: numbered objects that follow each other (a type's ``chain``).

Levels l0, l1, l2 or heights n0 .. n3 are a chain: each pair of objects numbered k and k + 1
states the type's ``chain`` sentences ("{1} is the level after {0}"), read by the templates like
any other. The number is the one the type's ``numerals`` pattern gives, or else the number after
a stem every object of the type shares; objects of the type numbered otherwise are reported, and
a text that states the chain's facts itself keeps its own.
"""

from __future__ import annotations

import re

from app.planning.domains.glossary import Glossary, fill
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Fact
from app.planning.rules.object_types import fits
from app.planning.rules.objects import diagnostic
from app.planning.rules.stated import TaskView, Unread, added_facts, read_stated

_STEM = re.compile(r"^(.*?)(\d+)$")


def _numbers(names: list[str], numerals: str | None) -> dict[int, str] | None:
    """Each object by its number, or None where one is not numbered the way the others are."""
    if numerals is not None:
        head, _, tail = numerals.partition("{}")
        shape = re.compile(f"^{re.escape(head)}(\\d+){re.escape(tail)}$")
        found = [(shape.match(n), n) for n in names]
        numbered = [(int(m.group(1)), n) for m, n in found if m is not None]
    else:
        stems = [(_STEM.match(n), n) for n in names]
        numbered = [(int(m.group(2)), n) for m, n in stems if m is not None]
        if len({m.group(1) for m, _ in stems if m is not None}) > 1:
            return None
    by_number = dict(numbered)
    if len(numbered) != len(names) or len(by_number) != len(names):
        return None
    return by_number


def chain_facts(
    glossary: Glossary, task: TaskView, init: list[Fact], diagnostics: list[Diagnostic]
) -> list[Fact]:
    """The facts each type's chain states of the task's objects, not already in ``init``."""
    added: list[Fact] = []
    stated = {f.predicate for f in init}
    for type_name, gloss in sorted(glossary.types.items()):
        if not gloss.chain:
            continue
        names = [o for o in task.objects.order if fits(task.model, task.types[o], (type_name,))]
        by_number = _numbers(names, gloss.numerals)
        if by_number is None:
            diagnostics.append(
                diagnostic("unread_chain", f"the {type_name} objects {', '.join(names)} are not "
                           "numbered alike; which follows which is not read", Severity.WARNING,
                           *names)
            )
            continue
        facts: list[Fact] = []
        try:
            for k in sorted(by_number):
                if k + 1 in by_number:
                    for phrase in gloss.chain:
                        facts.extend(read_stated(task, fill(phrase, (by_number[k], by_number[k + 1])),
                                                 goal=False))
        except Unread as unread:
            diagnostics.append(
                diagnostic("unread_glossary_sentence", f"the chain sentence '{unread}' of type "
                           f"{type_name} reads as no single fact; no chain is stated",
                           Severity.WARNING, str(unread))
            )
            continue
        own = sorted({f.predicate for f in facts} & stated)
        if own:
            diagnostics.append(
                diagnostic("chain_stated", f"the text states {', '.join(own)} itself; the "
                           f"{type_name} objects are not chained", Severity.INFO, type_name)
            )
            continue
        facts = [f for f in dict.fromkeys(facts) if f not in init]
        if facts:
            added.extend(facts)
            diagnostics.append(added_facts(
                "chained_objects", f"the {type_name} objects follow each other by number",
                facts))
    return added
