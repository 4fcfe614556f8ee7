"""Sentences that declare objects rather than state facts, read with the glossary's type nouns.

Recognised shapes (case-insensitive; the nouns are the glossary's, so they are domain-neutral):

- counts: "You have 3 blocks", "There are 2 rooms and 2 balls", "You control 2 robots", with
  optional names: "There are 6 places: place_0, place_1, ...", "3 blocks called b1, b2 and b3",
  "2 portables, o0 and o1" (as many names as the count, in apposition), and facts about them
  after the names ("2 blocks, b1 and b2, both clear": ``read_apposition``);
  a detail that counts another known noun counts it too ("1 shaker with 3 levels");
- typings: "b1 is a block", "b1 and b2 are blocks", "The blocks are b1 and b2", "Rooms: r1, r2";
- the objects of any domain, typed or not: "The objects are x, y, z", "Objects: x, y, z";
- a bare list of names, one line of a grid listing ("tile_0-1 tile_0-2 tile_0-3"): each item must
  contain a digit, so ordinary words are never taken for names;
- parts: "each robot has a left gripper and a right gripper": every object of the owner type has
  one object of the part type per modifier. The parts' names are not in the text; the extractor
  derives them from the naming its domain's worked example uses (``rules_parts``).
- count facts: a count item a predicate's count template reads ("3 dispensers for 3
  ingredients" with ``{0} for {1}``) states that fact of the i-th object of each count
  (``series``).

A count whose noun the glossary does not know ("6 balls" where balls are plain objects) is still
a declaration: the objects are then found from the facts that mention them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from app.planning.rules.templates import CompiledTemplate, split_items
from app.planning.rules.vocabulary import ITEM, NUMBER_WORDS, STOP_WORDS, Vocabulary

_COUNT_OPENERS = re.compile(
    r"^(?:you\s+(?:have|control|own|see|are\s+given)|there\s+(?:is|are|exists?)|"
    r"(?:we|i)\s+have|the\s+world\s+has|it\s+has)\s+(?P<rest>.+)$"
)
_COUNT_ITEM = re.compile(
    r"^(?P<n>\d+|" + "|".join(NUMBER_WORDS) + r")\s+(?P<noun>[a-z][a-z0-9\- ]*)$"
)
_NAMES_INTRO = re.compile(r"\s*(?::|\b(?:called|named)\b)\s*")
_NAME_LIST = re.compile(rf"^{ITEM}(?:(?:\s*,\s*(?:and\s+)?|\s+and\s+){ITEM})*$")
_BARE_NAMES = re.compile(rf"^{ITEM}(?:[\s,]+{ITEM})*$")
_IS_A = re.compile(r"^(?P<names>.+?)\s+(?:is|are)\s+(?:(?:a|an)\s+)?(?P<noun>[a-z][a-z0-9\- ]*)$")
_NOUN_ARE = re.compile(
    r"^(?:the\s+)?(?P<noun>[a-z][a-z\- ]*?)\s*(?:\s(?:is|are)\s*:?|:)\s*(?P<names>.+)$"
)
_PARTS = re.compile(
    r"^(?:each|every)\s+(?P<owner>[a-z][a-z\- ]*?)\s+"
    r"(?:has|have|owns|carries|comes\s+with|is\s+equipped\s+with)\s+(?P<parts>.+)$"
)
_PART_ITEM = re.compile(r"^(?:a|an|one)\s+(?P<phrase>[a-z][a-z\- ]*)$")
# Trailing detail of a counted noun: "1 shaker with 3 levels", "3 dispensers for 3 ingredients".
# A detail that is itself a count of a known noun is kept as one more count.
_NOUN_DETAIL = re.compile(r"\s+(?:with|for|of|in|on)\s+.*$")


@dataclass(frozen=True)
class CountDecl:
    noun: str
    type_name: str | None
    """None when the glossary does not know the noun."""
    count: int
    names: tuple[str, ...] = ()


@dataclass(frozen=True)
class TypeDecl:
    names: tuple[str, ...]
    type_name: str
    noun: str = ""
    """The noun phrase as written ("depot storeareas")."""


@dataclass(frozen=True)
class NameList:
    names: tuple[str, ...]


@dataclass(frozen=True)
class PartsDecl:
    owner_type: str
    part_type: str
    modifiers: tuple[str, ...]
    """One word group per part ("left", "right"), in the order the text gives them."""


@dataclass(frozen=True)
class CountFact:
    """A count item that states a predicate's fact of the counted objects, paired by index."""

    predicate: str
    template: str
    nouns: tuple[str, ...]
    """Per argument, the counted noun phrase as written ("dispensers")."""
    type_names: tuple[str, ...]
    counts: tuple[int, ...]


Declaration = CountDecl | TypeDecl | NameList | PartsDecl | CountFact


def _names(text: str, vocab: Vocabulary) -> tuple[str, ...] | None:
    text = text.strip()
    if _NAME_LIST.match(text):
        names = tuple(split_items(text))
    elif _BARE_NAMES.match(text):
        # Space-separated names ("depot48-1-1 depot48-1-2") only when each has a digit.
        names = tuple(n for n in re.split(r"[\s,]+", text) if n)
        if not all(any(ch.isdigit() for ch in n) for n in names):
            return None
    else:
        return None
    if any((n in STOP_WORDS and not _declarable(n)) or vocab.noun(n) is not None or n.isdigit()
           for n in names):
        return None
    return names


def _declarable(word: str) -> bool:
    """A word a list of names may hold though it is English: a letter ("a", "i") or a number
    word ("one"), as IPC tasks name blocks and widths; never a pronoun or a quantifier."""
    return len(word) == 1 or word in NUMBER_WORDS


_DECLARABLE_STOP_WORDS = frozenset(w for w in STOP_WORDS if _declarable(w))


def may_declare_words(text: str, properties: frozenset[str] = frozenset()) -> bool:
    """Whether a sentence has a word ``declared_words`` could find (most have none: a
    declaration need not be read for them); ``properties``: the glossary's property words."""
    words = set(text.lower().replace(",", " ").split())
    return not (_DECLARABLE_STOP_WORDS.isdisjoint(words) and properties.isdisjoint(words))


def declared_words(clause: str, vocab: Vocabulary, properties: frozenset[str] = frozenset()
                   ) -> tuple[str, ...]:
    """The names a declaration clause lists that are also English words ("The blocks are a, b
    and c": a) or the glossary's ``properties`` ("There are 2 numbers: zero and one": zero):
    the reader then takes them for names wherever a template's slot has them. Only candidates:
    the reader confirms the clause reads as this declaration (``Reader.declared_words``)."""
    found: list[str] = []
    if not may_declare_words(clause, properties):
        return ()
    for decl in read_declaration(clause, vocab) or ():
        if isinstance(decl, CountDecl | TypeDecl | NameList):
            found.extend(n for n in decl.names if n in STOP_WORDS or n in properties)
    return tuple(found)


def _count_item(text: str, vocab: Vocabulary) -> tuple[CountDecl, ...] | None:
    head, _, names_text = _split_names(text)
    match = _COUNT_ITEM.match(head.strip())
    if match is None:
        return None
    number = match.group("n")
    count = int(number) if number.isdigit() else NUMBER_WORDS[number]
    noun_phrase = match.group("noun").strip()
    detail = _NOUN_DETAIL.search(noun_phrase)
    extra: tuple[CountDecl, ...] = ()
    if detail is not None:
        # "1 shaker with 3 levels": the detail counts objects of its own.
        inner = _COUNT_ITEM.match(re.sub(r"^\s+\w+\s+", "", detail.group(0)))
        inner_decl = None if inner is None else _count_item(inner.group(0), vocab)
        if inner_decl is not None and inner_decl[0].type_name is not None:
            extra = inner_decl
        noun_phrase = noun_phrase[:detail.start()]
    names: tuple[str, ...] = ()
    if names_text:
        listed = _names(names_text, vocab)
        if listed is None:
            return None
        names = listed
    found = vocab.noun(noun_phrase)
    decl = CountDecl(noun_phrase, None if found is None else found.type_name, count, names)
    return (decl, *extra)


def _split_names(text: str) -> tuple[str, str, str]:
    parts = _NAMES_INTRO.split(text, maxsplit=1)
    if len(parts) == 2:
        return parts[0], "", parts[1]
    return text, "", ""


_APPOSED = re.compile(
    rf"^(?P<count>.+?),\s+(?P<names>{ITEM}(?:(?:\s*,\s*(?:and\s+)?|\s+and\s+){ITEM})+)$")


def _apposed(rest: str, vocab: Vocabulary) -> tuple[CountDecl, ...] | None:
    """"2 portables, o0 and o1": one count, then as many names as it counts, in apposition."""
    match = _APPOSED.match(rest)
    if match is None:
        return None
    found = _count_item(match.group("count"), vocab)
    names = _names(match.group("names"), vocab)
    if found is None or len(found) != 1 or found[0].names or names is None \
            or found[0].count != len(names):
        return None
    return (CountDecl(found[0].noun, found[0].type_name, found[0].count, names),)


def _counts(clause: str, vocab: Vocabulary) -> tuple[CountDecl, ...] | None:
    match = _COUNT_OPENERS.match(clause)
    if match is None:
        return None
    rest = match.group("rest")
    apposed = _apposed(rest, vocab)
    if apposed is not None:
        return apposed
    # A names list after ':' belongs to the last counted noun; split it off before the items.
    head, _, names_text = _split_names(rest)
    items = split_items(head)
    decls: list[CountDecl] = []
    for position, item in enumerate(items):
        text = item if position < len(items) - 1 or not names_text else f"{item}: {names_text}"
        found = _count_item(text, vocab)
        if found is None:
            return None
        decls.extend(found)
    return tuple(decls) if decls else None


_OBJECTS = re.compile(r"^(?:the\s+)?objects\s*(?:\s(?:are)\s*:?|:)\s*(?P<names>.+)$")


def _objects(clause: str, vocab: Vocabulary) -> NameList | None:
    """"The objects are x, y, z" (an untyped domain's way to list them): names of no type of
    their own, typed from the facts as any mentioned name (a glossary noun "objects" wins)."""
    match = _OBJECTS.match(clause)
    if match is None or vocab.nouns.get("objects") is not None:
        return None
    names = _names(match.group("names"), vocab)
    return None if names is None else NameList(names)


def _typing(clause: str, vocab: Vocabulary) -> TypeDecl | None:
    match = _IS_A.match(clause)
    if match is not None:
        said = match.group("noun").strip()
        noun = vocab.nouns.get(said)
        names = _names(match.group("names"), vocab)
        if names is None and match.group("names").strip() == said:
            # "cart is a cart": an object named as its type's noun (tidybot's); said of itself,
            # never a generic statement.
            names = (said,)
        if noun is not None and names is not None:
            return TypeDecl(names, noun.type_name, said)
    match = _NOUN_ARE.match(clause)
    if match is not None:
        phrase = match.group("noun").strip()
        # "The shaker and shot glasses are clean, empty": a list of nouns is a subject, not a
        # noun introducing names.
        noun = None if re.search(r"\band\b", phrase) else vocab.noun(phrase)
        names = _names(match.group("names"), vocab)
        # "The hands are empty" is a fact, not a name: a lone name without a digit must be
        # introduced by a colon ("Rooms: den").
        plain = names is not None and len(names) == 1 and not any(c.isdigit() for c in names[0])
        if noun is not None and names is not None and (not plain or ":" in clause):
            return TypeDecl(names, noun.type_name, phrase)
    return None


def _parts(clause: str, vocab: Vocabulary) -> PartsDecl | None:
    match = _PARTS.match(clause)
    if match is None:
        return None
    owner = vocab.nouns.get(match.group("owner").strip())
    if owner is None:
        return None
    part_type: str | None = None
    modifiers: list[str] = []
    for item in split_items(match.group("parts")):
        item_match = _PART_ITEM.match(item)
        if item_match is None:
            return None
        words = item_match.group("phrase").split()
        for cut in range(len(words)):
            noun = vocab.nouns.get(" ".join(words[cut:]))
            if noun is not None:
                break
        else:
            return None
        if part_type not in (None, noun.type_name):
            return None
        part_type = noun.type_name
        modifiers.append(" ".join(words[:cut]))
    if part_type is None:
        return None
    return PartsDecl(owner.type_name, part_type, tuple(modifiers))


def _bare_names(clause: str, vocab: Vocabulary) -> NameList | None:
    if not _BARE_NAMES.match(clause):
        return None
    names = tuple(n for n in re.split(r"[\s,]+", clause) if n)
    if not all(any(ch.isdigit() for ch in n) for n in names):
        return None
    if any(vocab.noun(n) is not None or n.isdigit() for n in names):
        return None
    return NameList(names)


def read_counts(clause: str, vocab: Vocabulary) -> tuple[CountDecl, ...] | None:
    """Read a normalised clause as counts ("You have 3 blocks"), or return None."""
    return _counts(clause, vocab)


def read_count_facts(
    clause: str, templates: tuple[CompiledTemplate, ...], vocab: Vocabulary
) -> tuple[CountFact, ...]:
    """The facts a count clause's items state by the predicates' count templates."""
    match = _COUNT_OPENERS.match(clause)
    if match is None:
        return ()
    found: list[CountFact] = []
    for item in split_items(_split_names(match.group("rest"))[0]):
        for compiled in templates:
            read = compiled.pattern.match(item) if compiled.counts else None
            if read is None:
                continue
            by_arg = [""] * len(compiled.slots)
            for position, arg in enumerate(compiled.slots):
                by_arg[arg] = read.group(position + 1)
            counted = [_COUNT_ITEM.match(text) for text in by_arg]
            nouns = [None if c is None else vocab.noun(c.group("noun").strip()) for c in counted]
            if any(c is None for c in counted) or any(n is None for n in nouns):
                continue
            numbers = [c.group("n") for c in counted if c is not None]
            found.append(CountFact(
                compiled.predicate, compiled.template,
                tuple(c.group("noun").strip() for c in counted if c is not None),
                tuple(n.type_name for n in nouns if n is not None),
                tuple(int(n) if n.isdigit() else NUMBER_WORDS[n] for n in numbers),
            ))
    return tuple(found)


_APPOSITION = re.compile(
    rf"^(?P<count>.+?),\s+(?P<names>{ITEM}(?:(?:\s*,\s*(?:and\s+)?|\s+and\s+){ITEM})*),\s+"
    r"(?P<facts>(?:both|all|each)\s+.+)$"
)
_LATER_QUANTIFIER = re.compile(r"(?:\s*,\s*(?:and\s+)?|\s+and\s+)(?:both|all|each)\s+")


def read_apposition(clause: str, vocab: Vocabulary) -> tuple[CountDecl, tuple[str, ...]] | None:
    """Read "There are 2 blocks, b1 and b2, both on the table and both clear" as a count with
    its names, and one clause per fact about them ("b1 and b2 are on the table", "b1 and b2
    are clear"); only where the names are as many as the count."""
    match = _APPOSITION.match(clause)
    if match is None:
        return None
    counts = _counts(match.group("count"), vocab)
    names = _names(match.group("names"), vocab)
    if counts is None or len(counts) != 1 or names is None or counts[0].names:
        return None
    count = counts[0]
    parts = _LATER_QUANTIFIER.split(re.sub(r"^(?:both|all|each)\s+", "", match.group("facts")))
    # Each fact is quantified on its own: "on the table and clear" could read "clear" as a name.
    if count.count != len(names) or any(re.search(r",|\band\b", p) for p in parts):
        return None
    subject = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"
    return (CountDecl(count.noun, count.type_name, count.count, names),
            tuple(f"{subject} are {part}" for part in parts))


def read_declaration(clause: str, vocab: Vocabulary) -> tuple[Declaration, ...] | None:
    """Read a normalised clause as object declarations, or return None when it is none."""
    counts = _counts(clause, vocab)
    if counts is not None:
        return counts
    for reader in (_parts, _objects, _typing, _bare_names):
        found = reader(clause, vocab)
        if found is not None:
            return (found,)
    return None
