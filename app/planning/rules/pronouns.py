"""A sentence that opens with a pronoun ("They are clear", "All of them are clear") about the
names the sentence before it opens with ("a1, a2 and a3 are on the table"): the pronoun is
spelled out as those names, only where that is the one thing it can mean: the sentence before
names nothing else (no other word with a digit), and "both" means two."""

from __future__ import annotations

import re
from dataclasses import replace

from app.planning.rules.sentences import Sentence
from app.planning.rules.vocabulary import ITEM

_PRONOUN = re.compile(r"^(?P<pronoun>they|(?P<quantifier>all|both|each)\s+of\s+them)\b", re.IGNORECASE)
_LIST = rf"{ITEM}(?:(?:\s*,\s*(?:and\s+)?|\s+and\s+){ITEM})+"
_OPENS_WITH_NAMES = re.compile(rf"^(?P<names>{_LIST})\s+(?P<rest>(?:are|were|should|must)\b.*)$",
                               re.IGNORECASE)
_SEPARATOR = re.compile(r"\s*,\s*(?:and\s+)?|\s+and\s+")


def _subject(sentence: Sentence) -> list[str] | None:
    match = _OPENS_WITH_NAMES.match(sentence.body.strip())
    if match is None or re.search(r"\d", match.group("rest")):
        return None
    names = [n for n in _SEPARATOR.split(match.group("names")) if n]
    return names if all(re.search(r"\d", n) for n in names) else None


def spell_pronouns(sentences: tuple[Sentence, ...]) -> tuple[Sentence, ...]:
    """The sentences with an opening pronoun spelled out where it can mean one list only."""
    spelled: list[Sentence] = []
    for index, sentence in enumerate(sentences):
        match = _PRONOUN.match(sentence.body)
        names = _subject(sentences[index - 1]) if match is not None and index > 0 else None
        if match is None or names is None or (
            (match.group("quantifier") or "").lower() == "both" and len(names) != 2
        ):
            spelled.append(sentence)
            continue
        listed = f"{', '.join(names[:-1])} and {names[-1]}"
        spelled.append(replace(sentence, body=listed + sentence.body[match.end():]))
    return tuple(spelled)
