"""Counted nouns the glossary does not know ("There are 2 rooms and 2 balls" where balls are plain
objects): a quantified mention ("All balls are in room1", "Both balls should be in room1") is
spelled out as the names of the counted objects before the sentences are read.

The names are the ones the text gives that spell the noun ("ball1", "ball2": exactly as many as
the count), else, where the text names none, the series the worked example names that count by
(``naming``), spelled the same way. Anything else leaves the sentence as it is, to be reported.
"""

from __future__ import annotations

import re
from dataclasses import replace

from app.planning.rules.declarations import read_counts
from app.planning.rules.implied import Namer
from app.planning.rules.sentences import Sentence
from app.planning.rules.templates import normalise_clause
from app.planning.rules.vocabulary import ITEM, Vocabulary

_NUMBERED = re.compile(r"^(?P<stem>.*?)[_\-]?(?P<number>\d+)$")


def _untyped_counts(sentences: tuple[Sentence, ...], vocab: Vocabulary) -> dict[str, int]:
    """Each noun the glossary does not know, counted once (a noun counted twice is left out)."""
    found: dict[str, int] = {}
    for sentence in sentences:
        for decl in read_counts(normalise_clause(sentence.body), vocab) or ():
            if decl.type_name is not None or decl.names or decl.noun in vocab.constants:
                continue
            found[decl.noun] = decl.count if decl.noun not in found else -1
    return {noun: count for noun, count in found.items() if count > 0}


def _stems(noun: str) -> set[str]:
    if " " in noun or not noun.endswith("s"):
        return set()
    stems = {noun[:-1]}
    if noun.endswith("es"):
        stems.add(noun[:-2])
    if noun.endswith("ies"):
        stems.add(noun[:-3] + "y")
    return stems


def _spells(name: str, stems: set[str]) -> bool:
    match = _NUMBERED.match(name)
    return match is not None and match.group("stem") in stems


def _number(name: str) -> int:
    match = _NUMBERED.match(name)
    return -1 if match is None else int(match.group("number"))


def _names(noun: str, count: int, words: set[str], namer: Namer) -> list[str] | None:
    stems = _stems(noun)
    if not stems:
        return None
    named = sorted((w for w in words if _spells(w, stems)), key=_number)
    if named:
        return named if len(named) == count else None
    series = [namer(noun, i) for i in range(1, count + 1)]
    if any(n is None or not re.fullmatch(ITEM, n) or not _spells(n, stems) for n in series):
        return None
    return [n for n in series if n is not None]


def spell_untyped_counts(
    sentences: tuple[Sentence, ...], vocab: Vocabulary, namer: Namer
) -> tuple[Sentence, ...]:
    """The sentences with "all/both/each/every <counted unknown noun>" spelled out as names."""
    counts = _untyped_counts(sentences, vocab)
    if not counts:
        return sentences
    words = {w for s in sentences for w in re.findall(ITEM, s.body.lower())}
    spelled: dict[str, str] = {}
    for noun, count in counts.items():
        names = _names(noun, count, words, namer)
        if names is not None and len(names) > 1:
            spelled[noun] = f"{', '.join(names[:-1])} and {names[-1]}"
    if not spelled:
        return sentences
    quantified = re.compile(
        r"\b(?:all|both|each|every)\s+(?:of\s+)?(?:the\s+)?(" + "|".join(map(re.escape, spelled))
        + r")\b", re.IGNORECASE,
    )
    return tuple(
        replace(s, body=quantified.sub(lambda m: spelled[m.group(1).lower()], s.body))
        for s in sentences
    )
