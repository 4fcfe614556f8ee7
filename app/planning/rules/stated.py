"""A sentence of the glossary (a chain's, a default's) read into facts about a task's objects.

It is read like the text's sentences, by the templates, so it states nothing a template does not;
unlike them it names no new objects: a name the task lacks makes it state nothing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Fact
from app.planning.model.pddl import DomainModel
from app.planning.rules.expansion import expand_facts
from app.planning.rules.numerals import Numbering, number_reading
from app.planning.rules.object_types import fits, overlaps
from app.planning.rules.objects import TaskObjects, diagnostic, slot_items
from app.planning.rules.reader import Reader, Reading, Slots
from app.planning.rules.sentences import Sentence
from app.planning.rules.settling import Chosen
from app.planning.rules.templates import TemplateMatch


class Unread(Exception):
    """The glossary's sentence reads as no single set of facts: the glossary is to be fixed."""


@dataclass(frozen=True)
class TaskView:
    """What reading a glossary sentence against one task needs."""

    reader: Reader
    numbering: Numbering
    model: DomainModel
    objects: TaskObjects
    types: Mapping[str, str]


def _fits(task: TaskView, match: TemplateMatch, slots: Slots) -> bool | None:
    """Whether the match's items fit its argument types; None where it names an unknown object."""
    signature = task.model.predicates[match.predicate].arg_types
    for allowed, items in zip(signature, slots, strict=True):
        for item in items:
            if item.name is not None:
                known = task.types.get(item.name) or task.model.constants.get(item.name)
                if known is None:
                    return None
                if not fits(task.model, known, allowed):
                    return False
            elif item.type_name is not None and not overlaps(task.model, item.type_name, allowed):
                return False
    return True


def read_stated(task: TaskView, text: str, *, goal: bool) -> list[Fact]:
    """The facts a glossary sentence states of the task's objects (none where it names an object
    the task lacks). Raises ``Unread`` where it is no reading, or several predicates' alike."""
    sentence = Sentence(-1, text, text, goal, False)
    pieces = task.reader.read(sentence)
    if not pieces or not all(isinstance(p, Reading) for p in pieces):
        raise Unread(text)
    chosen: list[Chosen] = []
    for piece in pieces:
        assert isinstance(piece, Reading)
        reading = number_reading(task.numbering, piece)
        fitting: list[Chosen] = []
        for alternative in reading.alternatives:
            slots = tuple(slot_items(task.objects, m) for m in alternative)
            verdicts = [_fits(task, m, s) for m, s in zip(alternative, slots, strict=True)]
            if any(v is None for v in verdicts):
                return []
            if all(verdicts):
                fitting.append(Chosen(sentence, alternative, slots))
        if len(fitting) != 1:
            raise Unread(text)
        chosen.extend(fitting)
    init, goal_facts = expand_facts(task.model, task.objects, task.types, chosen, {}, [])
    return goal_facts if goal else init


def added_facts(code: str, lead: str, facts: Sequence[Fact]) -> Diagnostic:
    """The info that glossary sentences added ``facts`` to a task: ``lead``, then the facts."""
    said = tuple(str(f) for f in facts)
    return diagnostic(code, f"{lead}: {', '.join(said)}", Severity.INFO, *said)
