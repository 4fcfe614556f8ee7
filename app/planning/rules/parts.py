"""Names for objects a task only implies: "each robot has a left gripper and a right gripper".

Such a sentence says every owner (robot) has one part (gripper) per modifier ("left", "right"),
but not what the parts are called. The naming is learned from the domain's own worked example,
which must contain a sentence of the same shape and name the parts in its extraction: a part that
shares a fact with its owner there ("(free robot1 lgripper1)") gives the pattern, with the
owner's name, or the owner's trailing number, as the variable part ("lgripper1" for "robot1" →
"lgripper" + number). Each modifier takes the example part whose name shares the longest prefix
with it ("left" → "lgripper1"), then the order of the example's objects. Without such an example,
the parts stay unnamed and the extractor says so.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from app.planning.domains.spec import DomainSpec
from app.planning.rules.declarations import PartsDecl, read_declaration
from app.planning.rules.sentences import split_sentences
from app.planning.rules.templates import normalise_clause
from app.planning.rules.vocabulary import Vocabulary

_NUMBER = re.compile(r"(\d+)$")


@dataclass(frozen=True)
class NamePattern:
    before: str
    variable: str
    """``owner`` (the owner's whole name) or ``number`` (its trailing number)."""
    after: str

    def name(self, owner: str) -> str | None:
        """Return the part's name for ``owner``, or None when the owner has no number."""
        if self.variable == "owner":
            return f"{self.before}{owner}{self.after}"
        number = _NUMBER.search(owner)
        return None if number is None else f"{self.before}{number.group(1)}{self.after}"


@dataclass(frozen=True)
class PartNaming:
    owner_type: str
    part_type: str
    patterns: Mapping[str, NamePattern]
    """Modifier → how a part with that modifier is named after its owner."""


def _pattern(part: str, owner: str) -> NamePattern | None:
    if owner in part:
        before, _, after = part.rpartition(owner)
        return NamePattern(before, "owner", after)
    number = _NUMBER.search(owner)
    if number is not None and number.group(1) in part:
        before, _, after = part.rpartition(number.group(1))
        return NamePattern(before, "number", after)
    return None


def _common_prefix(a: str, b: str) -> int:
    size = 0
    while size < min(len(a), len(b)) and a[size] == b[size]:
        size += 1
    return size


def _example_parts(spec: DomainSpec, vocab: Vocabulary) -> list[PartsDecl]:
    found: list[PartsDecl] = []
    for sentence in split_sentences(spec.example_task):
        clause = normalise_clause(sentence)
        for piece in [clause, *re.split(r"\s*[,;:]\s*", clause)]:
            for decl in read_declaration(piece, vocab) or ():
                if isinstance(decl, PartsDecl) and decl not in found:
                    found.append(decl)
    return found


def learn_part_naming(spec: DomainSpec, vocab: Vocabulary) -> tuple[PartNaming, ...]:
    """Learn how the worked example names implied parts; empty when it shows none."""
    example = spec.example_extraction
    facts = example.init + example.goal
    learned: list[PartNaming] = []
    for decl in _example_parts(spec, vocab):
        owners = [o.name for o in example.objects if o.type == decl.owner_type]
        parts = [o.name for o in example.objects if o.type == decl.part_type]
        for owner in owners:
            mine = [p for p in parts if any(owner in f.args and p in f.args for f in facts)]
            if len(mine) != len(decl.modifiers):
                continue
            patterns: dict[str, NamePattern] = {}
            free = list(mine)
            for modifier in decl.modifiers:
                best = max(free, key=lambda p: (_common_prefix(modifier, p), -free.index(p)))
                free.remove(best)
                pattern = _pattern(best, owner)
                if pattern is not None:
                    patterns[modifier] = pattern
            if len(patterns) == len(decl.modifiers):
                learned.append(
                    PartNaming(decl.owner_type, decl.part_type, MappingProxyType(patterns))
                )
                break
    return tuple(learned)
