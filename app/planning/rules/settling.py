"""Step 4 of the rule extractor: readings that several predicates' templates give alike ("robot1
is in room1": ``at-robby`` or ``at``) settled by the argument types, surest first."""

from __future__ import annotations

import heapq
from dataclasses import dataclass

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import ArgTypes, DomainModel
from app.planning.rules.object_types import ROOT, TypeEvidence, depth, fits, infer_type, overlaps
from app.planning.rules.objects import TaskObjects, diagnostic, slot_items
from app.planning.rules.reader import Reading, Slots
from app.planning.rules.sentences import Sentence
from app.planning.rules.templates import TemplateMatch


class TypeKnowledge:
    """Type evidence that grows as ambiguous readings are settled.

    What each object's type is known to be so far is kept up to date as evidence is added, so
    that ranking a reading costs the same however many objects the text names."""

    def __init__(self, model: DomainModel, objects: TaskObjects) -> None:
        self.model = model
        self.objects = objects
        self.constraints: dict[str, tuple[ArgTypes, ...]] = {}
        self.hints = {
            n: h for n in objects.order if (h := objects.vocab.type_hint(n)) is not None
        }
        self.arg_types = tuple(dict.fromkeys(
            a for p in model.predicates.values() for a in p.arg_types))
        """Every argument type list of the domain: what ``closed`` is asked about."""
        self._known: dict[str, str | None] = {}
        """``known`` of each object of the text."""
        self._known_types: dict[str, int] = {}
        """How many objects of the text are known to be of each type."""
        for name in objects.order:
            self._refresh(name)

    def add(self, predicate: str, slots: Slots) -> set[str]:
        """Add the evidence a reading gives; return the objects whose known type changed."""
        changed: set[str] = set()
        signature = self.model.predicates[predicate].arg_types
        for allowed, items in zip(signature, slots, strict=True):
            for item in items:
                name = item.name
                if name is None or name in self.objects.vocab.constants:
                    continue
                have = self.constraints.get(name, ())
                # A repeated constraint changes no verdict (``infer_type`` reads them as a set,
                # the first one first); keeping one each keeps inference constant per object.
                if allowed not in have:
                    self.constraints[name] = (*have, allowed)
                    # A name the text's objects lack is not tracked: say it may have changed.
                    if name not in self._known or self._refresh(name):
                        changed.add(name)
        return changed

    def _refresh(self, name: str) -> bool:
        """Re-infer the known type of an object of the text; tell whether it changed."""
        if name in self.objects.vocab.constants:
            return False
        before = self._known.get(name)
        verdict = infer_type(self.model, name, self.evidence())
        now = verdict.type_name if verdict.evidence and not verdict.conflict else None
        if name in self._known and now == before:
            return False
        if before is not None:
            self._known_types[before] -= 1
        if now is not None:
            self._known_types[now] = self._known_types.get(now, 0) + 1
        self._known[name] = now
        return True

    def evidence(self) -> TypeEvidence:
        # A view, not a copy: copying every object's evidence per query made settling cubic.
        return TypeEvidence(self.objects.declared, self.constraints, self.hints)

    def known(self, name: str) -> str | None:
        if name in self.objects.vocab.constants:
            return self.model.constants.get(name)
        if name in self._known:
            return self._known[name]
        verdict = infer_type(self.model, name, self.evidence())
        return verdict.type_name if verdict.evidence and not verdict.conflict else None

    def closed(self, allowed: ArgTypes) -> bool:
        """Tell whether every object of these types is already known (their count is reached)."""
        for type_name in allowed:
            if type_name == ROOT or type_name not in self.objects.counts:
                return False
            known = sum(count for t, count in self._known_types.items()
                        if fits(self.model, t, (type_name,)))
            if known < self.objects.counts[type_name]:
                return False
        return True

    def closed_state(self) -> tuple[bool, ...]:
        """``closed`` of every argument type list of the domain."""
        return tuple(self.closed(a) for a in self.arg_types)

    def rank(self, predicate: str, slots: Slots) -> tuple[int, int] | None:
        """Score a reading: None when the types rule it out, else (known fit, -unknown demand).

        A reading is preferred when objects of known type fill more specific argument types, and
        when objects of unknown type are asked to be of less specific ones.
        """
        signature = self.model.predicates[predicate].arg_types
        known_score = unknown_score = 0
        for allowed, items in zip(signature, slots, strict=True):
            specific = max(depth(self.model, t) for t in allowed)
            for item in items:
                if item.type_name is not None:
                    if not overlaps(self.model, item.type_name, allowed):
                        return None
                    known_score += specific
                    continue
                assert item.name is not None
                known = self.known(item.name)
                if known is not None:
                    if not fits(self.model, known, allowed):
                        return None
                    known_score += specific
                elif self.closed(allowed):
                    return None
                else:
                    unknown_score += specific
        return known_score, -unknown_score


@dataclass(frozen=True)
class Chosen:
    sentence: Sentence
    matches: tuple[TemplateMatch, ...]
    slots: tuple[Slots, ...]
    """Per match, per argument, the slot's items."""


Option = tuple[tuple[TemplateMatch, ...], tuple[Slots, ...]]
"""One predicate's matches of a reading and, per match, its slots' items."""


class _Pending:
    """The readings left to settle, each with the pick it would give now, surest first.

    A reading's ranks change only when an object it names changes its known type, or, for one
    naming an object of unknown type, when a type's count is reached (``TypeKnowledge.closed``): only
    those are ranked again after a pick, which keeps settling linear in the readings. Picks are
    as a scan of every pending reading in text order would choose them.
    """

    def __init__(self, options: dict[int, list[Option]], typing: TypeKnowledge) -> None:
        self.options = options
        self.typing = typing
        self.picks: dict[int, tuple[Option | None, Option | None]] = {}
        """Per reading: its pick when only one predicate fits, and when the best rank is unique."""
        self.heaps: tuple[list[int], list[int]] = ([], [])
        """Readings with a pick of each kind (stale entries are skipped when met)."""
        self.by_name: dict[str, set[int]] = {}
        self.open: set[int] = set()
        """Readings that name an object of unknown type: ``closed`` may change their ranks."""
        for index, alternatives in options.items():
            for _, slots in alternatives:
                for items in slots[0]:
                    for item in items:
                        if item.name is not None:
                            self.by_name.setdefault(item.name, set()).add(index)
            self._rank(index)
        self.closed = typing.closed_state()

    def _rank(self, index: int) -> None:
        options = self.options[index]
        typing = self.typing
        ranks = [typing.rank(alt[0].predicate, slots[0]) for alt, slots in options]
        viable = [(r, o) for r, o in zip(ranks, options, strict=True) if r is not None]
        strict = viable[0][1] if len(viable) == 1 else None
        loose = strict
        if len(viable) > 1:
            best = max(r for r, _ in viable)
            top = [o for r, o in viable if r == best]
            loose = top[0] if len(top) == 1 else None
        self.picks[index] = (strict, loose)
        for kind, pick in enumerate((strict, loose)):
            if pick is not None:
                heapq.heappush(self.heaps[kind], index)
        unknown = any(
            item.name is not None and typing.known(item.name) is None
            for _, slots in options for items in slots[0] for item in items)
        if unknown:
            self.open.add(index)
        else:
            self.open.discard(index)

    def next(self) -> tuple[int, Option] | None:
        """The first reading only one predicate fits, else the first with a unique best rank."""
        for kind, heap in enumerate(self.heaps):
            while heap and (heap[0] not in self.options or self.picks[heap[0]][kind] is None):
                heapq.heappop(heap)
            if heap:
                pick = self.picks[heap[0]][kind]
                assert pick is not None
                return heap[0], pick
        return None

    def take(self, index: int, pick: Option) -> None:
        """Settle a reading as ``pick``: its evidence is added, the readings it bears on re-ranked."""
        del self.options[index]
        self.open.discard(index)
        changed: set[str] = set()
        for slots in pick[1]:
            changed |= self.typing.add(pick[0][0].predicate, slots)
        stale = {i for name in changed for i in self.by_name.get(name, ()) if i in self.options}
        if changed:
            closed = self.typing.closed_state()
            if closed != self.closed:
                self.closed = closed
                stale |= self.open
        for i in sorted(stale):
            self._rank(i)


def settle(
    readings: list[Reading], objects: TaskObjects, typing: TypeKnowledge, diagnostics: list[Diagnostic]
) -> list[Chosen]:
    """Choose one predicate per reading, surest first; report the readings types cannot settle."""
    chosen: dict[int, Chosen] = {}
    pending: dict[int, list[Option]] = {}
    for index, reading in enumerate(readings):
        options = [
            (alt, tuple(slot_items(objects, m) for m in alt)) for alt in reading.alternatives
        ]
        if len(options) == 1:
            chosen[index] = Chosen(reading.sentence, options[0][0], options[0][1])
            for slots in options[0][1]:
                typing.add(options[0][0][0].predicate, slots)
        else:
            pending[index] = options
    # First the readings that only one predicate fits; then the best-ranked one, if unique.
    queue = _Pending(pending, typing)
    while (found := queue.next()) is not None:
        index, pick = found
        chosen[index] = Chosen(readings[index].sentence, pick[0], pick[1])
        queue.take(index, pick)
    for index in sorted(queue.options):
        sentence = readings[index].sentence
        names = sorted({alt[0].predicate for alt, _ in queue.options[index]})
        diagnostics.append(
            diagnostic("ambiguous_sentence", f"'{sentence.text}' reads as any of "
                       f"{', '.join(names)}; the argument types do not tell which",
                       Severity.WARNING, sentence.text)
        )
    return [chosen[i] for i in sorted(chosen)]



def refuse_mixed_lists(
    model: DomainModel, chosen: list[Chosen], types: dict[str, str]
) -> tuple[list[Chosen], list[Diagnostic]]:
    """Drop the readings that list objects of different types in an argument only the root
    type takes ("room1 and room2, and robot1 stay in room1": two phrases read as one subject,
    which gave rooms inside a room). A list under a real common supertype keeps its reading
    (barman's "shaker1 and shot1 are clean": both containers)."""
    kept: list[Chosen] = []
    found: list[Diagnostic] = []
    for reading in chosen:
        mixed = next((kinds for match, slots in zip(reading.matches, reading.slots, strict=True)
                      if (kinds := _mixed_kinds(model, match, slots, types))), None)
        if mixed is None:
            kept.append(reading)
            continue
        found.append(diagnostic(
            "mixed_list", f"could not read '{reading.sentence.text}': it lists objects of "
            f"different types ({', '.join(mixed)}) where the domain takes any object; state "
            "each kind in a sentence of its own", Severity.WARNING, reading.sentence.text))
    return kept, found


def _mixed_kinds(model: DomainModel, match: TemplateMatch, slots: Slots, types: dict[str, str]
                 ) -> list[str]:
    signature = model.predicates[match.predicate].arg_types
    for index, items in enumerate(slots):
        kinds = sorted({types[i.name] for i in items if i.name is not None and i.name in types})
        if len(kinds) > 1 and signature[index] == (ROOT,):
            return kinds
    return []
