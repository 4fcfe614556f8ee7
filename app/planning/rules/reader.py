"""Step 2 of the rule extractor: one sentence read as object declarations or as template
matches, split at its commas and "and"s into clauses when no reading covers it whole."""

from __future__ import annotations

import re
from dataclasses import dataclass

from app.planning.rules.declarations import (
    CountDecl,
    Declaration,
    NameList,
    TypeDecl,
    declared_words,
    read_apposition,
    read_count_facts,
    read_counts,
    read_declaration,
)
from app.planning.rules.sentences import Sentence, segment
from app.planning.rules.templates import (
    COPULA_RE,
    CompiledTemplate,
    TemplateMatch,
    has_or,
    match_clause,
    normalise_clause,
    property_words,
    split_items,
)
from app.planning.rules.vocabulary import Vocabulary


@dataclass(frozen=True)
class Item:
    """One list item of a slot: an object name, or a type noun standing for its objects."""

    name: str | None = None
    type_name: str | None = None
    every: bool = False
    """For a type noun: all its objects ("the robots"), else the only one ("the robot")."""
    word: str = ""
    """The noun as written (in its singular form), for a type noun."""


@dataclass(frozen=True)
class Reading:
    """A clause read as facts: one alternative per predicate whose templates matched best."""

    sentence: Sentence
    alternatives: tuple[tuple[TemplateMatch, ...], ...]


Piece = Reading | Declaration

_QUANTIFIED_WORD = re.compile(r"^(?:all|each|every|both)\s+(?:of\s+)?(?:(?:the|a|an)\s+)?(.+)$")
Slots = tuple[tuple[Item, ...], ...]
"""Per argument of one template match, the items its slot lists."""


class Reader:
    """Reads the sentences of one task; holds the compiled glossary while it does."""

    def __init__(self, vocab: Vocabulary, templates: tuple[CompiledTemplate, ...]) -> None:
        self.vocab = vocab
        self.templates = templates
        self.properties = property_words(templates)

    def recognise(self, sentence: Sentence, clause: str, *, known_nouns: bool = False,
                  names: frozenset[str] = frozenset()) -> list[Piece] | None:
        """Read one clause as facts or declarations; ``known_nouns``: a count of a noun the
        glossary does not know is no reading (``read`` tries the facts first); ``names``: the
        task's declared names that are also English words."""
        # A template that reads the whole clause states a fact, whatever else it looks like:
        # "There is a road from c1 to c2" is no count of one "road from c1 to c2". Counts
        # come before the other declaration shapes, whose loose wording ("the hubs are
        # fastened") a template may state better.
        matches = match_clause(self.templates, clause, implied=sentence.cue, goal=sentence.goal,
                               properties=self.properties, names=names)
        if sentence.goal:
            matches = [m for m in matches if not has_or(m)]
        matches = [m for m in matches if self._quantifies_nouns(m)]
        if matches:
            groups: dict[str, list[TemplateMatch]] = {}
            for match in matches:
                groups.setdefault(match.predicate, []).append(match)
            return [Reading(sentence, tuple(tuple(g) for g in groups.values()))]
        counts = read_counts(clause, self.vocab)
        if counts is not None and known_nouns and any(c.type_name is None for c in counts):
            return None
        if counts is not None:
            return [*counts, *read_count_facts(clause, self.templates, self.vocab)]
        declared = read_declaration(clause, self.vocab)
        # "The shaker is clean, empty" states properties; it does not name objects "clean", "empty".
        if declared is None or any(
            n in self.properties for d in declared if isinstance(d, CountDecl | TypeDecl | NameList)
            for n in d.names
        ):
            return None
        return list(declared)

    def declared_words(self, sentence: Sentence) -> tuple[str, ...]:
        """The names a sentence declares that are also English words or property words, where
        it reads whole as that declaration (as step 2 reads it): "a" of "The blocks are a, b
        and c", "zero" of "There are 2 numbers: zero and one"; never "clean" of "The shaker
        is clean, empty", which states properties."""
        clause = normalise_clause(sentence.body)
        found = declared_words(clause, self.vocab, self.properties)
        if not found:
            return ()
        pieces = self.recognise(sentence, clause) or []
        declared = {n for p in pieces if isinstance(p, CountDecl | TypeDecl | NameList)
                    for n in p.names}
        return tuple(n for n in found if n in declared)

    def _quantifies_nouns(self, match: TemplateMatch) -> bool:
        """A quantifier ranges over a type noun: "all balls" where balls are no type is unread,
        not an object named "balls"."""
        for slot in match.slots:
            for item in split_items(slot):
                found = _QUANTIFIED_WORD.match(item)
                if found is not None and self.vocab.nouns.get(found.group(1).strip()) is None:
                    return False
        return True

    def read(self, sentence: Sentence, names: frozenset[str] = frozenset()) -> list[Piece] | None:
        """Read a sentence whole or clause by clause; None where no reading covers it.
        ``names``: the words the task declares as names ("a", "one": ``declared_words``)."""
        clause = normalise_clause(sentence.body)
        if sentence.goal:
            clause = _GOAL_LEAD.sub("", clause)
        if not clause:
            return []

        whole = clause

        def facts_first(text: str) -> list[Piece] | None:
            return _whole_lists(self.recognise(sentence, text, known_nouns=True, names=names),
                                text == whole)

        def recognise(text: str) -> list[Piece] | None:
            return _whole_lists(self.recognise(sentence, text, names=names), text == whole)

        # "There is a road from c1 to c2 and a road from c2 to c3" reads as two facts before
        # it reads as counts of two nouns no glossary knows (which would state nothing).
        found = segment(clause, facts_first, COPULA_RE)
        if found is None:
            found = segment(clause, recognise, COPULA_RE)
        if found is not None:
            return found
        # Only where the words do not read as they are ("... an unplaced block at the end").
        clause = _TRAILING_TIME.sub("", clause)
        found = segment(clause, recognise, COPULA_RE) if clause else None
        if found is not None:
            return found
        repeated = _repeat_predicate(clause)
        if repeated is not None:
            # Each read on its own: a clause of the second must not take the first's subject.
            both = [segment(part, recognise, COPULA_RE) for part in repeated]
            return None if any(b is None for b in both) else [p for b in both if b for p in b]
        apposition = read_apposition(clause, self.vocab)
        if apposition is None:
            return None
        facts = [recognise(part) for part in apposition[1]]
        if any(f is None or not all(isinstance(p, Reading) for p in f) for f in facts):
            return None
        return [apposition[0], *(p for f in facts if f is not None for p in f)]


def _whole_lists(pieces: list[Piece] | None, whole: bool) -> list[Piece] | None:
    """A bare list of names is a line of its own (a grid row); cut out of a sentence it is the
    head of a list the clause after it continues ("x1, x2, x3 and x4 are in line")."""
    if whole or pieces is None or not any(isinstance(p, NameList) for p in pieces):
        return pieces
    return None


# Words that only introduce a goal sentence's facts ("What I would like is that b1 ends up ...").
_GOAL_LEAD = re.compile(
    r"^what\s+(?:i|we)\s+(?:would\s+like|'d\s+like|want|need|wish\s+for)\s+is\s+(?:that\s+|for\s+)?"
)
# When the facts hold adds nothing the sentence's place does not say ("... when you are done").
_TRAILING_TIME = re.compile(
    r"(?:\s*,)?\s+(?:when\s+(?:you\s+are|you're|you\s+have|it\s+is|it's|we\s+are)\s+"
    r"(?:done|finished|through)|(?:at|in|by)\s+the\s+end|right\s+now|at\s+the\s+moment|"
    r"to\s+begin\s+with|at\s+first|initially|currently)$"
)
_SO_ARE = re.compile(r"^(?P<first>.+?)(?:\s*,)?\s+and\s+so\s+(?:is|are)\s+(?P<subject>.+)$")
_SUBJECT_REST = re.compile(rf"^(?P<subject>.+?)\s+(?P<rest>(?:{COPULA_RE})\s+.+)$")


def _repeat_predicate(clause: str) -> tuple[str, str] | None:
    """Split "t1 and t2 are connected, and so are t2 and t3" into its first clause and the same
    words after the new subject ("t2 and t3 are connected"); None for any other clause."""
    match = _SO_ARE.match(clause)
    if match is None:
        return None
    first = _SUBJECT_REST.match(match.group("first"))
    if first is None:
        return None
    return match.group("first"), f"{match.group('subject')} {first.group('rest')}"

