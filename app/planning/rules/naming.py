"""Names for objects a task only counts: "You have a boot, 2 hubs, 2 nuts and 2 intact tyres".

Some task texts never name their objects; the names are a convention of the domain's tasks, and
the domain's worked example shows it. The extractor reads the example's own text with a
placeholder for each counted object its text does not name ("hub#1", "intact tyre#1"), and this
module lines the placeholders up with the objects of the example's extraction that the text does
not name either:

- a type counted under one noun phrase takes those objects in their natural order (by number);
- a type counted under several phrases ("flat tyres", "intact tyres") gives each example object
  to the phrase whose placeholders' facts it shares ("The intact tyres are in the boot" and
  ``(in r1 boot)`` put r1 with "intact tyres").

The names must then be one pattern with a running number ("the-hub1", "the-hub2"; "l0", "l1",
with its offset); the task's i-th counted object of that phrase is named the same way. A count
whose objects the example's text names in part ("2 shot glasses", then only "shot2 contains
cocktail1") shows its series in the extraction: all its objects of that type, exactly as many
as the count (two or more), in one such pattern. Without such an example, a count names nothing and the
extractor says so.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from app.planning.model.extraction import Extraction, Fact
from app.planning.rules.vocabulary import Vocabulary

_NUMBERED = re.compile(r"^(?P<before>.*?)(?P<number>\d+)(?P<after>\D*)$")


@dataclass(frozen=True)
class CountNaming:
    """How the i-th (from 1) counted object of one noun phrase is named."""

    before: str
    offset: int
    after: str

    def name(self, index: int) -> str:
        return f"{self.before}{index + self.offset}{self.after}"


@dataclass(frozen=True)
class Counted:
    """Objects a run created for one counted noun phrase, in index order."""

    type_name: str
    names: tuple[str, ...]


def phrase_key(phrase: str, vocab: Vocabulary) -> str:
    """Return the singular form of a noun phrase the glossary knows ("intact tyres" → "intact
    tyre"), so that a count and a later mention of the same phrase meet."""
    noun = vocab.nouns.get(phrase)
    if noun is None or not noun.plural:
        return phrase
    for singular in (phrase[:-1], phrase[:-2], phrase[:-3] + "y"):
        other = vocab.nouns.get(singular)
        if other is not None and other.type_name == noun.type_name and not other.plural:
            return singular
    return phrase


def placeholder(key: str, index: int) -> str:
    """The stand-in name of a counted object while the worked example is read."""
    return f"{key}#{index}"


def _natural(name: str) -> tuple[str, int, str]:
    match = _NUMBERED.match(name)
    if match is None:
        return name, -1, ""
    return match.group("before"), int(match.group("number")), match.group("after")


def _pattern(names: Sequence[str]) -> CountNaming | None:
    """Return the one numbered pattern all names follow, index 1 first, or None."""
    found: CountNaming | None = None
    for index, name in enumerate(names, start=1):
        match = _NUMBERED.match(name)
        if match is None:
            return None
        here = CountNaming(match.group("before"), int(match.group("number")) - index,
                           match.group("after"))
        if found is not None and here != found:
            return None
        found = here
    return found


def _shares(fact: Fact, mine: set[str], other: set[str], candidate: str, truth: Sequence[Fact]
            ) -> bool:
    """Tell whether ``fact``, with its own placeholders read as ``candidate``, is in ``truth``.

    Other placeholders stand for any object.
    """
    for true in truth:
        if true.predicate != fact.predicate or true.negated != fact.negated:
            continue
        if all(
            arg in other or (true_arg == candidate if arg in mine else true_arg == arg)
            for arg, true_arg in zip(fact.args, true.args, strict=True)
        ):
            return True
    return False


def _assign(
    keys: list[str], counted: Mapping[str, Counted], candidates: list[str], read: Extraction,
    example: Extraction,
) -> dict[str, list[str]] | None:
    """Give each candidate object to the phrase whose facts it shares most; None if unclear."""
    if len(keys) == 1:
        return {keys[0]: candidates}
    every = {n for c in counted.values() for n in c.names}
    given: dict[str, list[str]] = {k: [] for k in keys}
    for candidate in candidates:
        scores: dict[str, int] = {}
        for key in keys:
            mine = set(counted[key].names)
            scores[key] = sum(
                _shares(f, mine, every - mine, candidate, truth)
                for facts, truth in ((read.init, example.init), (read.goal, example.goal))
                for f in facts if mine & set(f.args)
            )
        best = max(scores.values())
        top = [k for k, s in scores.items() if s == best]
        if best == 0 or len(top) != 1:
            return None
        given[top[0]].append(candidate)
    if any(len(given[k]) != len(counted[k].names) for k in keys):
        return None
    return given


def _series(
    example: Extraction, read: Extraction, counted: Mapping[str, Counted],
    sizes: Mapping[str, tuple[str, int]],
) -> dict[str, CountNaming]:
    """The namings of counts the example's text names some objects of (no placeholders)."""
    learned: dict[str, CountNaming] = {}
    for key, (type_name, size) in sizes.items():
        # A type counted under several phrases: which of its objects is whose is not shown.
        if key in counted or sum(t == type_name for t, _ in sizes.values()) != 1:
            continue
        series = sorted((o.name for o in example.objects if o.type == type_name), key=_natural)
        named = {o.name for o in read.objects if o.type == type_name}
        pattern = _pattern(series)
        # One named object shows no running number ("There is 1 lamp: l1").
        if len(series) == size > 1 and named <= set(series) and pattern is not None:
            learned[key] = pattern
    return learned


def learn_count_naming(
    example: Extraction, read: Extraction, counted: Mapping[str, Counted],
    sizes: Mapping[str, tuple[str, int]] = MappingProxyType({}),
) -> Mapping[str, CountNaming]:
    """Learn, per counted noun phrase, how the example names its objects; {} when it cannot.

    ``read`` is the example's text as the extractor read it, with ``counted`` placeholders;
    ``sizes`` is every counted phrase's type and count there.
    """
    read_names = {o.name for o in read.objects}
    learned = _series(example, read, counted, sizes)
    for type_name in sorted({c.type_name for c in counted.values()}):
        keys = [k for k, c in counted.items() if c.type_name == type_name]
        candidates = sorted(
            (o.name for o in example.objects if o.type == type_name and o.name not in read_names),
            key=_natural,
        )
        if len(candidates) != sum(len(counted[k].names) for k in keys):
            continue
        given = _assign(keys, counted, candidates, read, example)
        if given is None:
            continue
        for key, names in given.items():
            pattern = _pattern(sorted(names, key=_natural))
            if pattern is not None:
                learned[key] = pattern
    return MappingProxyType(learned)
