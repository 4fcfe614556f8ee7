"""Step 3 of the rule extractor: the task's objects in first-mention order, what its
declarations and counts say about them, and the check that every count is named."""

from __future__ import annotations

import re
from collections.abc import Mapping

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import DomainModel
from app.planning.rules.declarations import CountDecl, CountFact, Declaration, NameList, TypeDecl
from app.planning.rules.naming import phrase_key
from app.planning.rules.object_types import fits
from app.planning.rules.reader import Item, Slots
from app.planning.rules.sentences import Sentence
from app.planning.rules.templates import TemplateMatch, split_items
from app.planning.rules.vocabulary import Vocabulary

MAX_COUNTED_OBJECTS = 1000
"""The most objects a count names ("1000 blocks"); a larger one is reported, not named: one
short sentence would otherwise make millions of objects."""
_QUANTIFIED = re.compile(r"^(?:(all|each|every|both)\s+(?:of\s+)?)?(?:(?:the|a|an)\s+)?(.+)$")


def diagnostic(code: str, message: str, severity: Severity, *subject: str) -> Diagnostic:
    return Diagnostic(level=1, code=code, message=message, severity=severity, subject=subject)


class TaskObjects:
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
        self.count_facts: list[tuple[CountFact, Sentence]] = []
        self.untyped_counts: dict[str, int] = {}
        """Nouns the glossary does not know, by how many the text counts ("2 balls")."""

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
                    diagnostic("count_too_large", f"the text counts {decl.count} {decl.noun}; objects "
                               f"are named from counts of at most {MAX_COUNTED_OBJECTS}",
                               Severity.WARNING, decl.noun)
                )
            if decl.type_name is None and not decl.names and decl.noun not in self.vocab.constants:
                self.untyped_counts.setdefault(decl.noun, decl.count)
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
        elif isinstance(decl, CountFact):
            self.count_facts.append((decl, sentence))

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
                diagnostic("type_conflict", f"'{name}' is declared both a {previous} and a {type_name}; "
                           f"kept {previous}", Severity.WARNING, name)
            )

    def item(self, text: str) -> Item:
        match = _QUANTIFIED.match(text)
        quantifier, word = (match.group(1), match.group(2)) if match else (None, text)
        word = word.strip()
        if word in self.vocab.constants or word in self.declared:
            return Item(name=word)
        noun = self.vocab.nouns.get(word)
        if noun is not None:
            return Item(
                type_name=noun.type_name, every=bool(quantifier) or noun.plural,
                word=phrase_key(word, self.vocab),
            )
        return Item(name=word)


def slot_items(objects: TaskObjects, match: TemplateMatch) -> Slots:
    return tuple(tuple(objects.item(i) for i in split_items(slot)) for slot in match.slots)



def count_checks(
    objects: TaskObjects, types: Mapping[str, str], model: DomainModel
) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    for type_name, count in objects.counts.items():
        named = [n for n in objects.order if fits(model, types[n], (type_name,))]
        if len(named) != count:
            noun = objects.count_nouns[type_name]
            found.append(
                diagnostic("count_mismatch", f"the text counts {count} {noun} but names {len(named)}"
                           + (f" ({', '.join(named)})" if named else "")
                           + "; unnamed objects are not invented", Severity.WARNING, *named)
            )
    return found
