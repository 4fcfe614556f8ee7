"""Split a task text into sentences and tell which of them state the goal.

The rule-based extractor reads one sentence at a time. Sentences end at ``.``, ``!`` or ``?``
followed by white space, at ``;`` and at line breaks (task texts list facts one a line or
separated by semicolons: "tile_1-1 is white; tile_1-2 is black"). The goal part starts at a
generic cue phrase ("Your goal is ...", "Goal:", "I want ...", "Make sure ..."): every sentence
after it is a goal sentence. Before any cue, a sentence worded as an obligation ("b1 should be on
b2", "must be", "needs to be") is a goal sentence too. The clause right after a cue may leave its
copula out ("I want b1 on top of b2"): its sentence is marked ``cue`` so that the templates'
copula-less variants read it. A sentence that opens with a command ("Put b1 on b2") is a goal
sentence and opens the goal part too.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import TypeVar

from app.planning.rules.vocabulary import ITEM, STOP_WORDS

T = TypeVar("T")

# A dot ends a sentence only before white space or the end: names and numbers such as "1.5" or
# "tile_1.2" keep theirs.
_SENTENCE_END = re.compile(r"(?<=[.!?])\s+|[;\n\r]+")
_TRAILING = re.compile(r"[\s.!?,;:]+$")
# A line break inside a sentence (prose wrapped at a width): the line ends with a word no
# sentence ends with, or the next opens with a conjunction (a comma: ``_join_comma_ends``).
# Joined before the split, so the rest of a wrapped goal sentence is no fact of its own.
_OPEN_ENDS = ("and", "or", "but", "that", "which", "while", "is", "are", "of", "to", "in", "on",
              "at", "with", "from", "the", "a", "an", "both", "its", "their", "by", "into", "onto",
              "than")
_WRAPPED = re.compile(
    r"(?P<end>(?<![\w\-])(?:" + "|".join(_OPEN_ENDS) + r"))[ \t]*\r?\n[ \t]*(?=\S)"
    r"|[ \t]*\r?\n[ \t]*(?=(?:and|or|but|which|while)\b)",
    re.IGNORECASE,
)

# Cue phrases that open the goal part. Matched at the start of a sentence (after an optional
# "now"/"then"); what follows the cue is the first goal clause, if any.
_GOAL_CUE = re.compile(
    r"^(?:(?:now|then|so)\s*,?\s+)?(?:"
    r"(?:your|the|our|my)\s+(?:final\s+)?(?:goal|objective|target|task)s?"
    r"(?:\s+state)?\s+(?:is|are|will\s+be)\b\s*:?"
    r"|(?:final\s+)?goals?(?:\s+state)?\s*:"
    r"|in\s+the\s+goal(?:\s+state)?\s*,?"
    r"|(?:i|we)(?:\s+(?:want|need|would\s+like|wish\s+for)|\s*['\u2019]d\s+like)\b"
    r"|make\s+sure\b|ensure\b"
    r"|(?:at|in)\s+the\s+end\s*,?"
    r"|(?:finally|eventually)\s*,?"
    r")\s*",
    re.IGNORECASE,
)
# Words after a cue that only introduce the goal clause ("... is that b1 is clear"); a purpose
# of plain words before "so that" too ("... is to build blocks so that the height at ...").
_CUE_FILLER = re.compile(
    r"^(?:(?:to\s+)?[a-z]+(?:\s+[a-z]+){0,5}?\s+so\s+that|"
    r"that|to\s+have|to\s+get|to\s+make|to\s+see|to\s+end\s+up\s+with|to|:)\s+",
    re.IGNORECASE,
)
# A sentence that opens with a command states a goal ("Put b1 on b2", "Please move ball1 to
# room2"); the verb stays in its body, for the templates worded as commands.
_IMPERATIVE = re.compile(
    r"^(?:please\s+)?((?:put|move|stack|bring|deliver|visit|take|carry|place)\s.*)$", re.IGNORECASE
)
# Obligation wording marks a goal sentence even before any cue.
# Where a sentence may be cut into clauses when no reading covers it whole.
_CLAUSE_CUT = re.compile(r"\s*,?\s+(?:and|but|while)\s+|\s*,\s*|\s*:\s+")
# A sentence that opens with the names it is about: the subject a later clause may leave out.
_NAMED_SUBJECT = re.compile(rf"^(?P<subject>{ITEM}(?:(?:\s*,\s*(?:and\s+)?|\s+and\s+){ITEM})*)\s+"
                            r"(?=[a-z])")
_NAME_JOINTS = re.compile(r"\s*,\s*(?:and\s+)?|\s+and\s+")
# Beyond this many cut points a sentence is not split (the search is quadratic in them).
MAX_CUTS = 40
_OBLIGATION = re.compile(
    r"\b(?:should|must|shall|needs?\s+to|has\s+to|have\s+to|ought\s+to|ends?\s+up)\b", re.IGNORECASE
)


@dataclass(frozen=True)
class Sentence:
    index: int
    """Position in the text, from 0: the order facts are reported in."""
    text: str
    """The sentence as written, without its final punctuation."""
    body: str
    """What states facts: the text, less the goal cue phrase when it has one."""
    goal: bool
    cue: bool
    """The sentence opens the goal part; its body may be empty or mere wording ("to move")."""


# A prose line that ends in a comma goes on ("Nothing is on peg2,\npeg3 or d1"); a row of a
# drawn grid may end in one too, so a line of names alone still ends there.
_COMMA_END = re.compile(r"(?m)^(?P<line>[^\n]*\S)[ \t]*,[ \t]*\r?\n[ \t]*(?=\S)")
_NAMES_ROW = re.compile(rf"^[\s,]*{ITEM}(?:[\s,]+{ITEM})*[\s,]*$", re.IGNORECASE)


def _join_comma_ends(text: str) -> str:
    def join(match: re.Match[str]) -> str:
        line = match.group("line")
        words = [w for w in re.split(r"[\s,]+", line.lower()) if w]
        row = _NAMES_ROW.match(line) is not None and all(any(c.isdigit() for c in w) for w in words)
        return match.group(0) if row else f"{line}, "
    return _COMMA_END.sub(join, text)


def split_sentences(text: str) -> list[str]:
    """Return the text's sentences, without final punctuation; empty ones are dropped."""
    joined = _WRAPPED.sub(lambda m: f"{m.group('end') or ''} ", _join_comma_ends(text))
    parts = (_TRAILING.sub("", p.strip()) for p in _SENTENCE_END.split(joined))
    return [p for p in parts if p]


def read_sentences(text: str) -> tuple[Sentence, ...]:
    """Split ``text`` and mark each sentence as initial state or goal."""
    sentences: list[Sentence] = []
    in_goal = False
    for index, raw in enumerate(split_sentences(text)):
        cue = _GOAL_CUE.match(raw)
        body = raw
        if cue is not None and cue.end() > 0:
            body = _CUE_FILLER.sub("", raw[cue.end():].strip()).strip()
            in_goal = True
        command = _IMPERATIVE.match(raw) if cue is None or cue.end() == 0 else None
        if command is not None:
            body = command.group(1)
            in_goal = True
        goal = in_goal or bool(_OBLIGATION.search(raw))
        sentences.append(Sentence(index, raw, body, goal, cue is not None and cue.end() > 0))
    return tuple(sentences)


def segment(
    text: str, recognise: Callable[[str], list[T] | None], copula: str
) -> list[T] | None:
    """Read ``text`` whole, else as a sequence of clauses cut at commas and conjunctions.

    ``recognise`` reads one clause or returns None. The first clause read whole wins, longest
    first, so a reading of the whole text beats any split of it. A later clause that does not
    read alone is retried with the sentence's subject and copula (``copula`` is its pattern)
    put back: "The boot is unlocked but is closed", "The shaker and the shot glasses are
    clean, empty, and on the table"; or, where the sentence opens with names, with those names
    put back before its verb: "p0 starts at f1 and has a destination of f0".
    """
    cuts = list(_CLAUSE_CUT.finditer(text))
    if len(cuts) > MAX_CUTS:
        return recognise(text)
    starts = [0] + [c.end() for c in cuts]
    ends = [c.start() for c in cuts] + [len(text)]
    lead = re.match(rf"^(?P<subject>.+?)\s+(?P<copula>{copula})\s+", text)
    copula_start = re.compile(rf"^(?:{copula})\s+")

    @cache
    def named() -> str | None:
        """The names the sentence opens with (looked for only where a clause needs them)."""
        found = _NAMED_SUBJECT.match(text)
        if found is None or any(w in STOP_WORDS for w in _NAME_JOINTS.split(found.group("subject"))):
            return None  # "the lift is at f0 and ...": no names to put back
        return found.group("subject")

    def read(i: int, j: int) -> list[T] | None:
        clause = text[starts[i]:ends[j]]
        found = recognise(clause)
        if found is not None or i == 0:
            return found
        if lead is not None and lead.end() <= starts[i]:
            subject = lead.group("subject")
            if copula_start.match(clause):
                return recognise(f"{subject} {clause}")
            found = recognise(f"{subject} {lead.group('copula')} {clause}")
        subject_names = named() if found is None else None
        if subject_names is not None and len(subject_names) < starts[i]:
            # "p0 starts at f1 and has a destination of f0": a verb's subject left out too.
            found = recognise(f"{subject_names} {clause}")
        return found

    @cache
    def from_piece(i: int) -> tuple[T, ...] | None:
        for j in range(len(starts) - 1, i - 1, -1):
            head = read(i, j)
            if head is None:
                continue
            if j == len(starts) - 1:
                return tuple(head)
            rest = from_piece(j + 1)
            if rest is not None:
                return tuple(head) + rest
        return None

    found = from_piece(0)
    return None if found is None else list(found)
