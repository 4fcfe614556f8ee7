"""The offline rule-based extractor: plainly worded task text → extraction JSON, no LLM.

It is the service's embedded default when no fast LLM is configured, a real baseline driven only
by the domain's glossary and schema, so it works for any domain whose glossary is written the way
its tasks are worded. The steps:

1. split the text into sentences and mark the goal part (``text_split``);
2. read each sentence as object declarations (``rules_declarations``) or as facts by matching the
   predicate templates (``template_match``); a sentence no reading covers whole is split at its
   commas and "and"s into clauses that are read one by one;
3. gather the objects: declared ones, and every name a fact mentions; type them from
   declarations, predicate signatures and their names (``rules_types``); a count alone never
   invents names;
4. settle sentences that several predicates' templates read alike ("robot1 is in room1":
   ``at-robby`` or ``at``) by the argument types, surest first;
5. name objects the text only counts ("2 hubs") and implied parts ("each robot has a left
   gripper ...") as the worked example does (``rules_naming``, ``rules_parts``); a counted noun
   phrase with a modifier the glossary reads as a fact ("2 intact tyres") states it;
6. expand quantified slots over the objects ("the robots' grippers"); two slots that range over
   as many objects each pair them up in order ("The nuts are tight on the hubs").

A sentence it cannot place is reported as a diagnostic, never guessed at. The output order is the
text's order, so the same text always gives the same extraction.
"""

from __future__ import annotations

import heapq
import itertools
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

from app.planning.domains.spec import DomainSpec
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.pddl import ArgTypes, DomainModel
from app.planning.model.text_cache import TextCache
from app.planning.rules.declarations import (
    CountDecl,
    Declaration,
    NameList,
    PartsDecl,
    TypeDecl,
    read_counts,
    read_declaration,
)
from app.planning.rules.naming import (
    Counted,
    CountNaming,
    learn_count_naming,
    phrase_key,
    placeholder,
)
from app.planning.rules.object_types import (
    ROOT,
    TypeEvidence,
    depth,
    fits,
    infer_type,
    overlaps,
)
from app.planning.rules.parts import PartNaming, learn_part_naming
from app.planning.rules.sentences import Sentence, read_sentences, segment
from app.planning.rules.templates import (
    COPULA_RE,
    CompiledTemplate,
    TemplateMatch,
    compile_templates,
    has_or,
    match_clause,
    normalise_clause,
    split_items,
)
from app.planning.rules.vocabulary import Vocabulary, vocabulary

MAX_COUNTED_OBJECTS = 1000
"""The most objects a count names ("1000 blocks"); a larger one is reported, not named: one
short sentence would otherwise make millions of objects."""
_NUMBERED_NAME = re.compile(r"^(?P<before>.*?\D)(?P<number>\d+)(?P<after>\D*)$")
_SINGLE_WORD = re.compile(r"^[a-z][a-z0-9_\-]*$")
_QUANTIFIED = re.compile(r"^(?:(all|each|every|both)\s+(?:of\s+)?)?(?:(?:the|a|an)\s+)?(.+)$")


@dataclass(frozen=True)
class RulesResult:
    extraction: Extraction
    diagnostics: tuple[Diagnostic, ...]


@dataclass(frozen=True)
class _Item:
    """One list item of a slot: an object name, or a type noun standing for its objects."""

    name: str | None = None
    type_name: str | None = None
    every: bool = False
    """For a type noun: all its objects ("the robots"), else the only one ("the robot")."""
    word: str = ""
    """The noun as written (in its singular form), for a type noun."""


@dataclass(frozen=True)
class _Reading:
    """A clause read as facts: one alternative per predicate whose templates matched best."""

    sentence: Sentence
    alternatives: tuple[tuple[TemplateMatch, ...], ...]


_Piece = _Reading | Declaration
_Namer = Callable[[str, int], str | None]
"""(noun phrase key, index from 1) → the name of a counted object the text does not name; for
one key it names every index or none."""
_Slots = tuple[tuple[_Item, ...], ...]
"""Per argument of one template match, the items its slot lists."""


def _d(code: str, message: str, severity: Severity, *subject: str) -> Diagnostic:
    return Diagnostic(level=1, code=code, message=message, severity=severity, subject=subject)


class _Reader:
    """Reads the sentences of one task; holds the compiled glossary while it does."""

    def __init__(self, vocab: Vocabulary, templates: tuple[CompiledTemplate, ...]) -> None:
        self.vocab = vocab
        self.templates = templates

    def recognise(self, sentence: Sentence, clause: str) -> list[_Piece] | None:
        # Counts have their own syntax; templates come before the other declaration shapes,
        # whose loose wording ("the hubs are fastened") a template may state better.
        counts = read_counts(clause, self.vocab)
        if counts is not None:
            return list(counts)
        matches = match_clause(self.templates, clause, implied=sentence.cue)
        if sentence.goal:
            matches = [m for m in matches if not has_or(m)]
        if matches:
            groups: dict[str, list[TemplateMatch]] = {}
            for match in matches:
                groups.setdefault(match.predicate, []).append(match)
            return [_Reading(sentence, tuple(tuple(g) for g in groups.values()))]
        declared = read_declaration(clause, self.vocab)
        return None if declared is None else list(declared)

    def read(self, sentence: Sentence) -> list[_Piece] | None:
        clause = normalise_clause(sentence.body)
        if not clause:
            return []
        return segment(clause, lambda c: self.recognise(sentence, c), COPULA_RE)


class _Objects:
    """The task's objects in first-mention order, with what the text says about their types."""

    def __init__(self, vocab: Vocabulary) -> None:
        self.vocab = vocab
        self.order: list[str] = []
        self._seen: set[str] = set()
        """``order`` as a set: a membership test on the list is linear, so a long text was
        quadratic."""
        self.declared: dict[str, str] = {}
        self.counts: dict[str, int] = {}
        self.count_nouns: dict[str, str] = {}
        self.counted: list[tuple[CountDecl, Sentence]] = []
        self.members: dict[str, tuple[str, ...]] = {}
        """Noun phrase key → the objects created for its count: what that phrase ranges over."""

    def mention(self, name: str) -> None:
        if name not in self._seen and name not in self.vocab.constants:
            self._seen.add(name)
            self.order.append(name)

    def declare(
        self, decl: Declaration, sentence: Sentence, diagnostics: list[Diagnostic]
    ) -> None:
        if isinstance(decl, CountDecl):
            if decl.count > MAX_COUNTED_OBJECTS:
                diagnostics.append(
                    _d("count_too_large", f"the text counts {decl.count} {decl.noun}; objects "
                       f"are named from counts of at most {MAX_COUNTED_OBJECTS}",
                       Severity.WARNING, decl.noun)
                )
            if decl.type_name is not None:
                self.counted.append((decl, sentence))
                self.counts[decl.type_name] = self.counts.get(decl.type_name, 0) + decl.count
                self.count_nouns[decl.type_name] = decl.noun
            for name in decl.names:
                self._typed(name, decl.type_name, diagnostics)
            self._group(decl.noun, decl.names)
        elif isinstance(decl, TypeDecl):
            for name in decl.names:
                self._typed(name, decl.type_name, diagnostics)
            self._group(decl.noun, decl.names)
        elif isinstance(decl, NameList):
            for name in decl.names:
                self.mention(name)

    def _group(self, noun: str, names: tuple[str, ...]) -> None:
        """Let a noun with a modifier range over the objects declared under it only.

        "Depot storeareas are: d1, d2" then "All depot storeareas are in depot48" means d1 and
        d2, not every store area.
        """
        key = phrase_key(noun, self.vocab)
        if not names or " " not in key or self.vocab.nouns.get(key) is None:
            return
        known = self.members.get(key, ())
        self.members[key] = known + tuple(n for n in names if n not in known)

    def _typed(self, name: str, type_name: str | None, diagnostics: list[Diagnostic]) -> None:
        self.mention(name)
        if type_name is None:
            return
        previous = self.declared.setdefault(name, type_name)
        if previous != type_name:
            diagnostics.append(
                _d("type_conflict", f"'{name}' is declared both a {previous} and a {type_name}; "
                   f"kept {previous}", Severity.WARNING, name)
            )

    def item(self, text: str) -> _Item:
        match = _QUANTIFIED.match(text)
        quantifier, word = (match.group(1), match.group(2)) if match else (None, text)
        word = word.strip()
        if word in self.vocab.constants or word in self.declared:
            return _Item(name=word)
        noun = self.vocab.nouns.get(word)
        if noun is not None:
            return _Item(
                type_name=noun.type_name, every=bool(quantifier) or noun.plural,
                word=phrase_key(word, self.vocab),
            )
        return _Item(name=word)


def _slot_items(objects: _Objects, match: TemplateMatch) -> _Slots:
    return tuple(tuple(objects.item(i) for i in split_items(slot)) for slot in match.slots)


class _Typing:
    """Type evidence that grows as ambiguous readings are settled.

    What each object's type is known to be so far is kept up to date as evidence is added, so
    that ranking a reading costs the same however many objects the text names."""

    def __init__(self, model: DomainModel, objects: _Objects) -> None:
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

    def add(self, predicate: str, slots: _Slots) -> set[str]:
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

    def rank(self, predicate: str, slots: _Slots) -> tuple[int, int] | None:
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
class _Chosen:
    sentence: Sentence
    matches: tuple[TemplateMatch, ...]
    slots: tuple[_Slots, ...]
    """Per match, per argument, the slot's items."""


_Option = tuple[tuple[TemplateMatch, ...], tuple[_Slots, ...]]
"""One predicate's matches of a reading and, per match, its slots' items."""


class _Pending:
    """The readings left to settle, each with the pick it would give now, surest first.

    A reading's ranks change only when an object it names changes its known type, or, for one
    naming an object of unknown type, when a type's count is reached (``_Typing.closed``): only
    those are ranked again after a pick, which keeps settling linear in the readings. Picks are
    as a scan of every pending reading in text order would choose them.
    """

    def __init__(self, options: dict[int, list[_Option]], typing: _Typing) -> None:
        self.options = options
        self.typing = typing
        self.picks: dict[int, tuple[_Option | None, _Option | None]] = {}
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

    def next(self) -> tuple[int, _Option] | None:
        """The first reading only one predicate fits, else the first with a unique best rank."""
        for kind, heap in enumerate(self.heaps):
            while heap and (heap[0] not in self.options or self.picks[heap[0]][kind] is None):
                heapq.heappop(heap)
            if heap:
                pick = self.picks[heap[0]][kind]
                assert pick is not None
                return heap[0], pick
        return None

    def take(self, index: int, pick: _Option) -> None:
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


def _settle(
    readings: list[_Reading], objects: _Objects, typing: _Typing, diagnostics: list[Diagnostic]
) -> list[_Chosen]:
    """Choose one predicate per reading, surest first; report the readings types cannot settle."""
    chosen: dict[int, _Chosen] = {}
    pending: dict[int, list[_Option]] = {}
    for index, reading in enumerate(readings):
        options = [
            (alt, tuple(_slot_items(objects, m) for m in alt)) for alt in reading.alternatives
        ]
        if len(options) == 1:
            chosen[index] = _Chosen(reading.sentence, options[0][0], options[0][1])
            for slots in options[0][1]:
                typing.add(options[0][0][0].predicate, slots)
        else:
            pending[index] = options
    # First the readings that only one predicate fits; then the best-ranked one, if unique.
    queue = _Pending(pending, typing)
    while (found := queue.next()) is not None:
        index, pick = found
        chosen[index] = _Chosen(readings[index].sentence, pick[0], pick[1])
        queue.take(index, pick)
    for index in sorted(queue.options):
        sentence = readings[index].sentence
        names = sorted({alt[0].predicate for alt, _ in queue.options[index]})
        diagnostics.append(
            _d("ambiguous_sentence", f"'{sentence.text}' reads as any of "
               f"{', '.join(names)}; the argument types do not tell which",
               Severity.WARNING, sentence.text)
        )
    return [chosen[i] for i in sorted(chosen)]


def _name_parts(
    parts_decls: list[PartsDecl], namings: tuple[PartNaming, ...], objects: _Objects,
    types: Mapping[str, str], model: DomainModel, diagnostics: list[Diagnostic],
) -> dict[str, list[str]]:
    """Create the implied parts of every owner; return owner → its parts."""
    parts: dict[str, list[str]] = {}
    for decl in parts_decls:
        naming = next(
            (n for n in namings
             if n.owner_type == decl.owner_type and n.part_type == decl.part_type), None,
        )
        owners = [n for n in objects.order if fits(model, types.get(n, ROOT), (decl.owner_type,))]
        for owner in owners:
            for modifier in decl.modifiers:
                pattern = None if naming is None else naming.patterns.get(modifier)
                name = None if pattern is None else pattern.name(owner)
                if name is None:
                    diagnostics.append(
                        _d("unnamed_parts", f"the text says each {decl.owner_type} has a "
                           f"{modifier} {decl.part_type}, but the domain's example shows no "
                           f"naming for it (owner '{owner}')", Severity.WARNING, owner)
                    )
                    continue
                objects.declared.setdefault(name, decl.part_type)
                objects.mention(name)
                if name not in parts.setdefault(owner, []):
                    parts[owner].append(name)
    return parts


def _name_by_nouns(
    chosen: list[_Chosen], objects: _Objects, types: dict[str, str], model: DomainModel
) -> None:
    """Let "the boot" name the one object of its type when the text names none otherwise.

    A text with a single thing of a kind often calls it by its noun alone ("The boot is closed",
    "connected to loadarea"); that noun is then the object's name.
    """
    for reading in chosen:
        for slots in reading.slots:
            for items in slots:
                for item in items:
                    if item.type_name is None or item.every or not _SINGLE_WORD.match(item.word):
                        continue
                    if any(fits(model, t, (item.type_name,)) for t in types.values()):
                        continue
                    if any(fits(model, t, (item.type_name,)) for t in model.constants.values()):
                        continue
                    objects.declared.setdefault(item.word, item.type_name)
                    objects.mention(item.word)
                    types[item.word] = item.type_name


def _expand(
    chosen: _Chosen, objects: list[str], types: Mapping[str, str], model: DomainModel,
    parts: _Parts, members_of: Mapping[str, tuple[str, ...]], diagnostics: list[Diagnostic],
) -> list[Fact]:
    """Ground a chosen reading into facts: lists give one fact each, type nouns range over."""
    facts: list[Fact] = []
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
                if not item.every and len(members) != 1:
                    diagnostics.append(
                        _d("unresolved_reference", f"'{chosen.sentence.text}': 'the "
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
class _Parts:
    """The implied parts of the text's owners ("each robot has a left gripper"), indexed."""

    mine: Mapping[str, frozenset[str]]
    """Owner → its parts."""
    owners_of: Mapping[str, frozenset[str]]
    """Part → its owners."""
    every: frozenset[str]
    """Every owner's parts together."""

    @classmethod
    def of(cls, parts: Mapping[str, list[str]]) -> _Parts:
        owners_of: dict[str, set[str]] = {}
        for owner, names in parts.items():
            for name in names:
                owners_of.setdefault(name, set()).add(owner)
        return cls({o: frozenset(n) for o, n in parts.items()},
                   {p: frozenset(o) for p, o in owners_of.items()},
                   frozenset(owners_of))


def _combinations(
    slots: _Slots, choices: list[list[_ArgOption]], parts: _Parts,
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


def _pairs_with_owner(combo: tuple[_ArgOption, ...], parts: _Parts) -> bool:
    """A part a type noun ranges over goes with its own owner only ("the robots' grippers")."""
    for owner, _ in combo:
        mine = parts.mine.get(owner)
        if mine is None:
            continue
        for name, quantified in combo:
            if quantified and name in parts.every and name not in mine:
                return False
    return True


def _owned_product(choices: list[list[_ArgOption]], parts: _Parts) -> list[tuple[_ArgOption, ...]]:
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


def _names_in(text: str, known: set[str]) -> list[str]:
    return [w for w in re.findall(r"[a-z0-9][a-z0-9_\-]*", text.lower()) if w in known]


def extract_with_rules(spec: DomainSpec, text: str) -> RulesResult:
    """Read a plainly worded task into an extraction, with a diagnostic per unplaced sentence."""
    return _read(spec, text).result


def text_names(spec: DomainSpec, text: str) -> frozenset[str]:
    """Return the object names a task text gives, as this reader sees them: the names it
    states, the names its counts and implied parts get by the domain's naming rule, every
    index of a count included (the text may name some of its objects and count the rest)."""
    run = _read(spec, text)
    return frozenset(o.name for o in run.result.extraction.objects) | run.derivable


@dataclass(frozen=True)
class _Prepared:
    """What reading any task of one domain needs: the compiled glossary and the naming rules."""

    reader: _Reader
    naming: Mapping[str, CountNaming]


PREPARED: TextCache[_Prepared] = TextCache(max_chars=4_000_000, max_entry_chars=1_000_000)
"""Prepared readers by domain texts: compiling the templates and reading the worked example is
half the cost of one task (barman: 40 of 80 ms under cProfile)."""


def _prepare(spec: DomainSpec) -> _Prepared:
    vocab = vocabulary(spec)
    reader = _Reader(vocab, compile_templates(spec, vocab))
    # The worked example, read with stand-ins for what it only counts, shows how such objects
    # are named in this domain's tasks.
    example = _run(spec, reader, spec.example_task, placeholder)
    naming = learn_count_naming(spec.example_extraction, example.result.extraction,
                                example.counted)
    return _Prepared(reader, naming)


def _read(spec: DomainSpec, text: str) -> _Run:
    # Keyed by both texts the spec is read from; a spec built in code (no texts) is not kept.
    key = f"{spec.id}\0{spec.pddl_text}\0{spec.yaml_text}"
    prepared = (PREPARED.get(key, lambda _: _prepare(spec)) if spec.yaml_text and spec.pddl_text
                else _prepare(spec))
    naming = prepared.naming

    def namer(key: str, index: int) -> str | None:
        pattern = naming.get(key)
        return None if pattern is None else pattern.name(index)

    return _run(spec, prepared.reader, text, namer)


@dataclass(frozen=True)
class _Run:
    result: RulesResult
    counted: Mapping[str, Counted] = field(default_factory=dict)
    """The objects created for counts the text does not name, by noun phrase key."""
    derivable: frozenset[str] = frozenset()
    """The names the domain's naming rule gives every counted object (see ``text_names``)."""


def _run(spec: DomainSpec, reader: _Reader, text: str, namer: _Namer) -> _Run:
    vocab = reader.vocab
    diagnostics: list[Diagnostic] = []
    objects = _Objects(vocab)
    readings: list[_Reading] = []
    parts_decls: list[PartsDecl] = []
    unread_cues: list[Sentence] = []
    sentences = read_sentences(text)
    # A sentence's reading depends only on its wording and marks: a repeated one is read once.
    read: dict[tuple[str, bool, bool], list[_Piece] | None] = {}
    for sentence in sentences:
        wording = (sentence.body, sentence.goal, sentence.cue)
        if wording not in read:
            read[wording] = reader.read(sentence)
        pieces = read[wording]
        if pieces is not None:
            pieces = [replace(p, sentence=sentence) if isinstance(p, _Reading) else p
                      for p in pieces]
        if pieces is None:
            if sentence.cue:
                unread_cues.append(sentence)
            elif sentence.goal:
                # A goal read in part is a different task: the plan would be wrong, not partial.
                diagnostics.append(
                    _d("unread_goal_sentence", f"could not read the goal sentence "
                       f"'{sentence.text}'; the goal is not understood", Severity.ERROR,
                       sentence.text)
                )
            else:
                diagnostics.append(
                    _d("unplaced_sentence", f"could not read '{sentence.text}' as facts or "
                       "objects of this domain", Severity.WARNING, sentence.text)
                )
            continue
        for piece in pieces:
            if isinstance(piece, _Reading):
                readings.append(piece)
                for alternative in piece.alternatives:
                    for match in alternative:
                        for items in _slot_items(objects, match):
                            for item in items:
                                if item.name is not None:
                                    objects.mention(item.name)
            elif isinstance(piece, PartsDecl):
                parts_decls.append(piece)
            else:
                if (isinstance(piece, CountDecl) and piece.type_name is None
                        and piece.noun not in vocab.constants):
                    diagnostics.append(
                        _d("unknown_noun", f"'{piece.noun}' is not a type noun of this domain; "
                           f"its count ({piece.count}) is not used", Severity.INFO, piece.noun)
                    )
                objects.declare(piece, sentence, diagnostics)
    known_names = set(objects.order)
    for sentence in unread_cues:
        # A cue sentence's wording ("Your goal is to move the blocks") states nothing; it is only
        # unplaced when it names objects of the task.
        if _names_in(sentence.body, known_names):
            diagnostics.append(
                _d("unread_goal_sentence", f"could not read the goal in '{sentence.text}'; "
                   "the goal is not understood", Severity.ERROR, sentence.text)
            )
    model = spec.model
    typing = _Typing(model, objects)
    chosen = _settle(readings, objects, typing, diagnostics)
    evidence = typing.evidence()
    types: dict[str, str] = {}
    for name in objects.order:
        verdict = infer_type(model, name, evidence)
        types[name] = verdict.type_name
        if verdict.conflict:
            diagnostics.append(
                _d("type_conflict", f"'{name}' fills argument positions no single type fits; "
                   f"typed {verdict.type_name}", Severity.WARNING, name)
            )
    counted = _name_counted(objects, types, model, namer)
    derivable = _derivable_names(objects, types, model, namer)
    chosen = _merge(chosen, _modifier_facts(reader, objects, counted))
    parts = _name_parts(
        parts_decls, learn_part_naming(spec, vocab), objects, types, model, diagnostics
    )
    _name_by_nouns(chosen, objects, types, model)
    for name in objects.order:
        types.setdefault(name, objects.declared.get(name, ROOT))
    all_objects = list(objects.order)
    in_scope = all_objects + sorted(c for c in model.constants if c not in types)
    init: list[Fact] = []
    goal: list[Fact] = []
    # The facts already in init / goal: a membership test on the lists was quadratic.
    stated: tuple[set[Fact], set[Fact]] = (set(), set())
    # Built once, not per reading: each is as large as the text's objects.
    all_types = {**types, **_constant_types(model)}
    indexed = _Parts.of(parts)
    for reading in chosen:
        for fact in _expand(reading, in_scope, all_types, model, indexed, objects.members,
                            diagnostics):
            target, seen = (goal, stated[1]) if reading.sentence.goal else (init, stated[0])
            if fact.negated and not reading.sentence.goal:
                diagnostics.append(
                    _d("negated_initial_fact", f"{fact} in the initial state is implied by the "
                       "closed world and is dropped", Severity.INFO, str(fact))
                )
                continue
            if fact not in seen:
                seen.add(fact)
                target.append(fact)
    diagnostics.extend(_count_checks(objects, types, model))
    extraction = Extraction(
        objects=tuple(ObjectDecl(n, types[n]) for n in all_objects),
        init=tuple(init),
        goal=tuple(goal),
    )
    return _Run(RulesResult(extraction, tuple(diagnostics)), counted, derivable)


def _derivable_names(
    objects: _Objects, types: Mapping[str, str], model: DomainModel, namer: _Namer
) -> frozenset[str]:
    """Every name the text's counts give their objects, also where the text names some of them
    itself: by the domain's naming rule, else by the one numbered pattern the named ones follow
    ("4 shot glasses" and shot1 .. shot3 named: shot4 too; numbered from 0 when one is)."""
    names: set[str] = set()
    # A count no larger than one already read for its noun gives a subset of that one's names.
    done: dict[tuple[str, str | None], int] = {}
    numbered_of: dict[str, tuple[int, list[re.Match[str]]]] = {}
    for decl, _ in objects.counted:
        key = phrase_key(decl.noun, objects.vocab)
        if decl.count > MAX_COUNTED_OBJECTS or decl.count <= done.get((key, decl.type_name), 0):
            continue
        done[(key, decl.type_name)] = decl.count
        by_rule = [n for i in range(1, decl.count + 1) if (n := namer(key, i)) is not None]
        names.update(by_rule)
        if by_rule or decl.type_name is None:
            continue
        if decl.type_name not in numbered_of:
            named = [n for n in objects.order if fits(model, types[n], (decl.type_name,))]
            numbered_of[decl.type_name] = (len(named), [
                m for n in named if (m := _NUMBERED_NAME.match(n)) is not None])
        count_named, numbered = numbered_of[decl.type_name]
        shapes = {(m.group("before"), m.group("after")) for m in numbered}
        if len(numbered) != count_named or len(shapes) != 1 or count_named >= decl.count:
            continue
        before, after = shapes.pop()
        first = 0 if any(int(m.group("number")) == 0 for m in numbered) else 1
        names.update(f"{before}{i}{after}" for i in range(first, first + decl.count))
    return frozenset(names)


def _name_counted(
    objects: _Objects, types: dict[str, str], model: DomainModel, namer: _Namer
) -> dict[str, Counted]:
    """Create the objects of counts whose type the text names no object of, where ``namer``
    knows how; return them by noun phrase key."""
    named = set(types.values())
    created: dict[str, Counted] = {}
    for decl, _ in objects.counted:
        assert decl.type_name is not None
        key = phrase_key(decl.noun, objects.vocab)
        if decl.names or key in created or any(fits(model, t, (decl.type_name,)) for t in named):
            continue
        # No name for the first: this count is passed over below, whatever its size.
        if decl.count > MAX_COUNTED_OBJECTS or namer(key, 1) is None:
            continue
        names = [namer(key, i) for i in range(1, decl.count + 1)]
        if not names or any(n is None or n in types for n in names):
            continue
        ready = tuple(n for n in names if n is not None)
        for name in ready:
            objects.declared[name] = decl.type_name
            objects.mention(name)
            types[name] = decl.type_name
        objects.members[key] = ready
        created[key] = Counted(decl.type_name, ready)
    return created


def _modifier_facts(
    reader: _Reader, objects: _Objects, counted: Mapping[str, Counted]
) -> list[_Chosen]:
    """Read a counted phrase's modifier as a fact of its objects: "2 intact tyres" are intact.

    The modifier is what precedes a noun of the same type ("intact" + "tyres"); it counts only
    when "<object> is <modifier>" reads as exactly one predicate's fact.
    """
    found: list[_Chosen] = []
    # A repeated count states the same facts again, later: the first one's stand.
    read: set[tuple[str, tuple[str, ...]]] = set()
    for decl, sentence in objects.counted:
        key = phrase_key(decl.noun, objects.vocab)
        members = decl.names or (counted[key].names if key in counted else ())
        words = decl.noun.split()
        modifier = next(
            (" ".join(words[:cut]) for cut in range(1, len(words))
             if (tail := objects.vocab.nouns.get(" ".join(words[cut:]))) is not None
             and tail.type_name == decl.type_name),
            None,
        )
        if modifier is None or not members or (modifier, members) in read:
            continue
        read.add((modifier, members))
        for member in members:
            matches = match_clause(reader.templates, f"{member} is {modifier}")
            if len({m.predicate for m in matches}) != 1 or any(m.negated for m in matches):
                continue
            plain = replace(sentence, goal=False)
            found.append(_Chosen(plain, (matches[0],), (_slot_items(objects, matches[0]),)))
    return found


def _merge(chosen: list[_Chosen], more: list[_Chosen]) -> list[_Chosen]:
    """Put facts read from declarations among the others in text order."""
    return sorted([*chosen, *more], key=lambda c: c.sentence.index)


def _constant_types(model: DomainModel) -> dict[str, str]:
    return dict(model.constants)


def _count_checks(
    objects: _Objects, types: Mapping[str, str], model: DomainModel
) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    for type_name, count in objects.counts.items():
        named = [n for n in objects.order if fits(model, types[n], (type_name,))]
        if len(named) != count:
            noun = objects.count_nouns[type_name]
            found.append(
                _d("count_mismatch", f"the text counts {count} {noun} but names {len(named)}"
                   + (f" ({', '.join(named)})" if named else "")
                   + "; unnamed objects are not invented", Severity.WARNING, *named)
            )
    return found
