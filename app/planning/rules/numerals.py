"""Step 2b of the rule extractor: objects that stand for numbers (a type's ``numerals``).

A type with ``numerals: "n{}"`` names its objects by their number. A bare number in a slot of
that type reads as the object ("the height at pos-1-2 is 3" → n3), and a sentence of the type's
``up_to`` phrases ("the maximum height of blocks is 3") declares the objects n0 .. n3.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType

from app.planning.domains.spec import DomainSpec
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import DomainModel
from app.planning.rules.declarations import TypeDecl
from app.planning.rules.objects import MAX_COUNTED_OBJECTS, diagnostic
from app.planning.rules.reader import Piece, Reading
from app.planning.rules.sentences import Sentence
from app.planning.rules.templates import TemplateMatch, normalise_clause, split_items
from app.planning.rules.vocabulary import NUMBER_WORDS

_WORDS = {w: n for w, n in NUMBER_WORDS.items() if w not in ("a", "an")}
_NUMBER = r"\d+|" + "|".join(_WORDS)


def number(word: str) -> int | None:
    """The number a word writes ("3", "three"), or None."""
    if word.isdigit():
        return int(word)
    return _WORDS.get(word)


@dataclass(frozen=True)
class Numbering:
    """The domain's numbered types: name patterns, and the phrases giving the largest number."""

    patterns: Mapping[str, str]
    """Type → the name pattern of its objects ("n{}")."""
    up_to: tuple[tuple[re.Pattern[str], str], ...]
    """A phrase giving the largest number, compiled, and its type."""
    model: DomainModel

    def pattern_for(self, predicate: str, position: int) -> str | None:
        """The name pattern a number in this argument stands for: its type's, when one has it."""
        signature = self.model.predicates.get(predicate)
        if signature is None or position >= len(signature.arg_types):
            return None
        found = {self.patterns[t] for t in signature.arg_types[position] if t in self.patterns}
        return next(iter(found)) if len(found) == 1 else None


def numbering(spec: DomainSpec) -> Numbering:
    patterns = {name: gloss.numerals for name, gloss in spec.glossary.types.items()
                if gloss.numerals is not None}
    up_to = tuple(
        (re.compile("^" + r"\s+".join(re.escape(w) for w in normalise_clause(p).split())
                    .replace(re.escape("{}"), f"({_NUMBER})") + "$"), name)
        for name, gloss in sorted(spec.glossary.types.items()) for p in gloss.up_to
    )
    return Numbering(MappingProxyType(patterns), up_to, spec.model)


def _numbered(numbering: Numbering, match: TemplateMatch) -> TemplateMatch:
    slots = list(match.slots)
    for position, slot in enumerate(slots):
        pattern = numbering.pattern_for(match.predicate, position)
        if pattern is None:
            continue
        items = split_items(slot)
        numbers = [number(i) for i in items]
        if any(n is not None for n in numbers):
            slots[position] = ", ".join(i if n is None else pattern.format(n)
                                        for i, n in zip(items, numbers, strict=True))
    return replace(match, slots=tuple(slots))


def number_reading(numbering: Numbering, reading: Reading) -> Reading:
    """The reading with each number in a numbered type's slot read as that type's object."""
    if not numbering.patterns:
        return reading
    return replace(reading, alternatives=tuple(
        tuple(_numbered(numbering, m) for m in alternative) for alternative in reading.alternatives
    ))


def _declared_range(numbering: Numbering, sentence: Sentence,
                    diagnostics: list[Diagnostic]) -> list[Piece] | None:
    if sentence.goal:
        return None
    clause = normalise_clause(sentence.body)
    for phrase, type_name in numbering.up_to:
        found = phrase.match(clause)
        if found is None:
            continue
        top = number(found.group(1))
        assert top is not None
        if top >= MAX_COUNTED_OBJECTS:
            diagnostics.append(
                diagnostic("count_too_large", f"'{sentence.text}' gives {top + 1} numbered objects; "
                           f"at most {MAX_COUNTED_OBJECTS} are named", Severity.WARNING, sentence.text)
            )
            return []
        pattern = numbering.patterns[type_name]
        return [TypeDecl(tuple(pattern.format(k) for k in range(top + 1)), type_name)]
    return None


def read_numbers(
    numbering: Numbering, read: list[tuple[Sentence, list[Piece] | None]],
    diagnostics: list[Diagnostic],
) -> list[tuple[Sentence, list[Piece] | None]]:
    """Numbers as numbered objects; a sentence giving the largest number declares them all."""
    if not numbering.patterns:
        return read
    found: list[tuple[Sentence, list[Piece] | None]] = []
    for sentence, pieces in read:
        if pieces is None:
            pieces = _declared_range(numbering, sentence, diagnostics)
        else:
            pieces = [number_reading(numbering, p) if isinstance(p, Reading) else p for p in pieces]
        found.append((sentence, pieces))
    return found
