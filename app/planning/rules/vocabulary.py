"""The words a domain's glossary gives the rule-based extractor: type nouns and constants.

Everything the extractor knows about a domain comes from here and from the predicate templates
(``templates``): no per-domain rules. A type's nouns are the words tasks use for it ("block",
"blocks"); a noun is taken as plural when another noun of the same type is its singular form
("robots" next to "robot"), so "the robots" ranges over every robot.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from app.planning.domains.spec import DomainSpec

ITEM = r"[a-z0-9][a-z0-9_\-]*"
"""An identifier-like token: what an object name looks like in a task text. It may end in ``-``
or ``_`` as PDDL names may ("forks-0-"): a task's declared name is read as it is spelled."""

# Words that are never object names: a slot that would capture one does not match.
STOP_WORDS = frozenset(
    {
        "a", "an", "the", "it", "its", "they", "them", "their", "this", "that", "these", "those",
        "there", "here", "and", "or", "of", "to", "in", "on", "at", "by", "with", "from", "into",
        "onto", "is", "are", "be", "been", "was", "were", "not", "no", "nothing", "something",
        "anything", "everything", "one", "other", "another", "each", "every", "all", "both",
        "some", "any", "none", "you", "your", "i", "we", "our", "he", "she", "his", "her",
        "which", "what", "who", "top", "also", "still", "now", "then", "should", "must",
    }
)

NUMBER_WORDS = MappingProxyType(
    {
        "a": 1, "an": 1, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6,
        "seven": 7, "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12,
    }
)


@dataclass(frozen=True)
class Noun:
    type_name: str
    plural: bool


@dataclass(frozen=True)
class Vocabulary:
    nouns: Mapping[str, Noun]
    """Lower-case noun phrase → the type it names."""
    constants: frozenset[str]
    multiword: tuple[str, ...]
    """Nouns of several words, longest first (they must be matched as one slot item)."""

    def noun(self, phrase: str) -> Noun | None:
        """Return the type a noun phrase names, trying the whole phrase, then its tail words.

        "unpainted floor tiles" finds "floor tiles" or "tiles" when the glossary has them.
        """
        words = phrase.split()
        for start in range(len(words)):
            found = self.nouns.get(" ".join(words[start:]))
            if found is not None:
                return found
        return None

    def type_hint(self, name: str) -> str | None:
        """Return the type a name spells out ("room1", "place_0", "tile_1-1"), or None.

        A name is a noun of a type followed by a number (optionally after ``_`` or ``-``); the
        longest matching noun wins. It is only a hint: the predicate signatures overrule it.
        """
        best: tuple[int, str] | None = None
        for noun, info in self.nouns.items():
            squashed = noun.replace(" ", "")
            if re.fullmatch(re.escape(squashed) + r"[_\-]?\d[a-z0-9_\-]*", name) and (
                best is None or len(squashed) > best[0]
            ):
                best = (len(squashed), info.type_name)
        return None if best is None else best[1]


def _is_plural(noun: str, same_type: list[str]) -> bool:
    for other in same_type:
        if other == noun:
            continue
        if noun in {other + "s", other + "es"} or (
            other.endswith("y") and noun == other[:-1] + "ies"
        ):
            return True
    return False


def vocabulary(spec: DomainSpec) -> Vocabulary:
    """Collect the nouns and constants of a domain's glossary."""
    nouns: dict[str, Noun] = {}
    for type_name in sorted(spec.glossary.types):
        forms = [n.lower().strip() for n in spec.glossary.types[type_name].nouns]
        for form in forms:
            # The first type to claim a noun keeps it: a noun naming two types would be a guess.
            nouns.setdefault(form, Noun(type_name, _is_plural(form, forms)))
    multiword = tuple(sorted((n for n in nouns if " " in n), key=lambda n: (-len(n), n)))
    constants = frozenset(c.lower() for c in spec.model.constants)
    return Vocabulary(MappingProxyType(nouns), constants, multiword)
