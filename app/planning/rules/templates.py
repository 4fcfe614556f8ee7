"""Glossary templates compiled to regular expressions that read facts out of a clause.

A template such as ``"{0} is on top of {1}"`` becomes a case-insensitive pattern where each slot
captures object names and the literal words are matched loosely:

- the copula (``is``, ``are``, ``has been``) also matches its goal and plural variants ("should
  be", "must be", "needs to be", "are"), and its negation ("is not", "should not be") gives a
  negated fact, so "b1 should not be on b2" needs no template of its own;
- articles (``the``, ``a``, ``an``) are optional everywhere;
- a possessive ``'s`` after a slot also matches the plural possessive ("the robots' grippers");
- a slot captures a name ("b1"), a list of names ("b1, b2 and b3": one fact each), or a type noun
  with an optional quantifier ("the robots", "each robot", "all blocks"), which the extractor
  expands over the objects of that type.

A goal clause right after a cue phrase may leave its copula out ("I want b1 on top of b2", "Your
goal is to have the balls in room2"): each template with a copula also compiles to an *implied*
variant without it (and one with a bare "not" for its negation), which only such clauses try.

A one-slot template worded with a participle ("{0} has been visited") also reads the command
"visit {0}", in goal clauses only. An attribute template ("the shape of {0} is {1}") also reads
its other wordings ("{0} has a shape of {1}", "{0}'s shape is {1}": ``attributes``).

A predicate's *count templates* ("{0} for {1}") compile with a counted noun in each slot ("3
dispensers"); only a count's items try them (``declarations.read_count_facts``).

A match's score is the number of literal letters its template has: when several templates match
one clause, the most literal one wins ("b1 is on the table" is ``on-table``, not ``on`` a "table").

Kept whole (~420 lines): compiling a template and matching a clause share the one set of copula,
article and slot patterns above; apart, each half would import the other's private pieces.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from app.planning.domains.spec import DomainSpec
from app.planning.rules.attributes import attribute_wordings
from app.planning.rules.vocabulary import ITEM, NUMBER_WORDS, STOP_WORDS, Vocabulary

_COPULA = (
    "is", "are", "was", "were", "be", "been", "has been", "have been", "is being", "are being",
    "is still", "are still", "is now", "are now", "remains", "remain", "stays", "stay",
    "should be", "should all be", "should both be", "should have been", "should remain",
    "should stay", "must be", "must have been", "must remain", "must stay", "needs to be",
    "need to be", "has to be", "have to be", "ought to be", "will be", "shall be", "are all",
    "are both", "to be", "to stay", "to remain", "ends up", "end up", "should end up",
    "must end up", "needs to end up", "has to end up", "to end up", "should all end up",
)
_NEGATED_COPULA = (
    "is not", "are not", "isn't", "aren't", "was not", "were not", "has not been",
    "have not been", "hasn't been", "haven't been", "is no longer", "are no longer",
    "should not be", "shouldn't be", "should not have been", "should never be",
    "should no longer be", "must not be", "mustn't be", "must not have been", "must never be",
    "must no longer be", "cannot be", "can't be", "will not be", "won't be", "is never",
    "are never", "not to be",
)
_TEMPLATE_COPULA = ("has been", "have been", "is", "are", "was", "were")
_TEMPLATE_NEGATED = (
    "has not been", "have not been", "is not", "are not", "isn't", "aren't", "is no longer",
    "are no longer", "was not", "were not",
)
_ARTICLES = frozenset({"the", "a", "an"})
_SLOT_TOKEN = re.compile(r"\{(\d+)\}")
# "or" lists too: "robot1 can paint in white or black" states both facts of a state; in a goal
# an "or" is a choice no extraction can express, so goal clauses refuse it (``has_or``).
_SEPARATOR = r"(?:\s*,\s*(?:(?:and|or)\s+)?|\s+(?:and|or)\s+)"
_OR = re.compile(r"(?:^|[\s,])or\s")
_QUANTIFIER = r"(?:(?:all|each|every|both)\s+(?:of\s+)?)?(?:(?:the|a|an)\s+)?"


def _alternatives(phrases: tuple[str, ...]) -> str:
    ordered = sorted(phrases, key=lambda p: (-len(p), p))
    return "(?:" + "|".join(r"\s+".join(re.escape(w) for w in p.split()) for p in ordered) + ")"


COPULA_RE = _alternatives(_COPULA)
NEGATED_COPULA_RE = _alternatives(_NEGATED_COPULA)


def normalise_clause(text: str) -> str:
    """Lower-case, unify apostrophes and spaces, drop end punctuation: what templates see."""
    text = text.replace("\u2019", "'").replace("\u2018", "'").lower()
    text = re.sub(r"\s+", " ", text).strip()
    return re.sub(r"[\s.!?,;:]+$", "", text)


def item_pattern(vocab: Vocabulary) -> str:
    """The pattern one list item captures: a name or a noun, optionally quantified."""
    multi = "".join(r"\s+".join(re.escape(w) for w in n.split()) + "|" for n in vocab.multiword)
    return f"{_QUANTIFIER}(?:{multi}{ITEM})"


def slot_pattern(vocab: Vocabulary) -> str:
    """The pattern one slot captures: names or nouns, optionally quantified, as a list."""
    item = item_pattern(vocab)
    return f"{item}(?:{_SEPARATOR}{item})*"


def has_or(match: TemplateMatch) -> bool:
    """Tell whether a slot of the match lists alternatives ("white or black")."""
    return any(_OR.search(slot) for slot in match.slots)


def split_items(slot_text: str) -> list[str]:
    """Split a captured slot into its list items ("b1, b2 and b3" → three items)."""
    return [p.strip() for p in re.split(_SEPARATOR, slot_text) if p.strip()]


@dataclass(frozen=True)
class CompiledTemplate:
    predicate: str
    template: str
    negated: bool
    pattern: re.Pattern[str]
    score: int
    slots: tuple[int, ...]
    """The argument index each capture group fills, in order of appearance."""
    implied: bool = False
    """The template with its copula left out: only tried on a clause right after a goal cue."""
    numbered: frozenset[int] = frozenset()
    """The arguments of a numbered type (``numerals``): a bare number may fill them ("is 3")."""
    counts: bool = False
    """A count template: each slot is a counted noun ("3 dispensers"), tried on count items only."""
    command: bool = False
    """A command derived from a participle ("{0} has been visited": "visit {0}"): goals only."""
    words: frozenset[str] = frozenset()
    """Words the pattern matches only as themselves, each a whole word of any clause it reads:
    a clause lacking one is not tried (most of a reading's regex matches, perf/RESULTS.md)."""


@dataclass(frozen=True)
class TemplateMatch:
    predicate: str
    negated: bool
    slots: tuple[str, ...]
    """The captured text of each argument, by argument index."""
    score: int
    template: str


@dataclass(frozen=True)
class _Piece:
    pattern: str
    tight: bool = False
    """No white space before it (a possessive sticks to its slot)."""
    optional: bool = False
    """An optional article: it carries its own trailing white space."""


def _literal(words: list[str], negate: bool, after_slot: bool
             ) -> tuple[list[_Piece], int, set[str]]:
    """Compile literal words into pieces; return them, their score (letters matched) and the
    words matched only as themselves."""
    pieces: list[_Piece] = []
    score = 0
    plain: set[str] = set()
    i = 0
    while i < len(words):
        size, replacement = _copula_at(words, i, negate)
        if size:
            pieces.append(_Piece(replacement))
            i += size
            continue
        word = words[i]
        if word in _ARTICLES:
            pieces.append(_Piece(r"(?:(?:the|a|an)\s+)?", optional=True))
        elif word == "'s":
            pieces.append(_Piece(r"(?:'s|')", tight=True))
            score += 1
        elif i == 0 and after_slot:
            pieces.append(_Piece(_verb(word)))
            score += sum(ch.isalpha() for ch in word)
        else:
            pieces.append(_Piece(re.escape(word)))
            score += sum(ch.isalpha() for ch in word)
            plain.add(word)
        i += 1
    return pieces, score, plain


_MODAL = r"(?:should|must|will|shall|needs?\s+to|has\s+to|have\s+to)\s+"


def _bare(verb: str) -> str | None:
    """Return the plural / infinitive form of a third-person verb ("stands" → "stand")."""
    if verb == "has":
        return "have"
    if verb.endswith("ies") and len(verb) > 4:
        return verb[:-3] + "y"
    if re.search(r"(?:sh|ch|ss|x|z)es$", verb):
        return verb[:-2]
    if verb.endswith("s") and not verb.endswith(("ss", "us", "is")) and len(verb) > 2:
        return verb[:-1]
    return None


def _verb(word: str) -> str:
    """A verb right after its subject slot also agrees with a plural subject or follows a modal.

    "{0} stands in {1}" reads "lamp_2 and lamp_3 stand in the cellar" and "lamp_1 should stand
    in the hall".
    """
    bare = _bare(word)
    if bare is None:
        return re.escape(word)
    return f"(?:{re.escape(word)}|(?:{_MODAL})?{re.escape(bare)})"


def _copula_at(words: list[str], i: int, negate: bool) -> tuple[int, str]:
    """Return the length of the copula phrase at ``words[i]`` (0 if none) and its pattern."""
    for phrases, pattern in (
        (_TEMPLATE_NEGATED, NEGATED_COPULA_RE),
        (_TEMPLATE_COPULA, NEGATED_COPULA_RE if negate else COPULA_RE),
    ):
        for phrase in sorted(phrases, key=lambda p: -len(p.split())):
            size = len(phrase.split())
            if words[i:i + size] == phrase.split():
                return size, pattern
    return 0, ""


def _join(pieces: list[_Piece]) -> str:
    regex = ""
    previous: _Piece | None = None
    for piece in pieces:
        if previous is not None and not piece.tight and not previous.optional:
            regex += r"\s+"
        regex += piece.pattern
        previous = piece
    return regex


_LIST_JOINT = re.compile(r"^\s*(?:,|,?\s*and)\s*$")
# Between the slots of a list template: a comma, "and", or both (the Oxford comma or not).
_LIST_SEPARATOR = r"(?:\s*,\s*(?:and\s+)?|\s+and\s+)"


def _listed_slots(parts: list[str]) -> set[int]:
    """The positions (in ``parts``, split at slots) of the slots a template joins as a list
    with a comma: "{0}, {1}, and {2} are partners"; "{0} and {1} are connected" is no list."""
    listed: set[int] = set()
    run: list[int] = []
    comma = False
    for index in range(1, len(parts), 2):
        run.append(index)
        joint = parts[index + 1] if index + 2 < len(parts) else None
        if joint is not None and _LIST_JOINT.match(joint):
            comma = comma or "," in joint
            continue
        if comma and len(run) > 1:
            listed.update(run)
        run, comma = [], False
    return listed


def _compile(
    predicate: str, template: str, slot: str, *, negated: bool, auto_negate: bool,
    implied: bool = False, one: str | None = None,
) -> CompiledTemplate:
    """``one``: what a slot captures where the template lists its slots (a single item);
    without it, such slots capture as any other."""
    text = normalise_clause(template)
    # Separate a possessive from its slot so it is read as a word of its own.
    text = re.sub(r"(\{\d+\})'s\b", r"\1 's", text)
    pieces: list[_Piece] = []
    score = 0
    slots: list[int] = []
    words: set[str] = set()
    parts = _SLOT_TOKEN.split(text)
    listed = _listed_slots(parts) if one is not None else set()
    for index, part in enumerate(parts):
        if index % 2 == 1:
            # A listed slot is one name: a list of lists would be ambiguous.
            pieces.append(_Piece(f"({one if index in listed else slot})"))
            slots.append(int(part))
        elif index - 1 in listed and index + 1 in listed:
            pieces.append(_Piece(_LIST_SEPARATOR, tight=True, optional=True))
        else:
            literal, literal_score, plain = _literal(part.split(), auto_negate,
                                                     after_slot=index > 0)
            pieces.extend(literal)
            score += literal_score
            words |= plain
    pattern = re.compile("^" + _join(pieces) + "$")
    # Scores count letters twice so that a template written out beats an automatic negation of
    # the same words ("{0} is not inflated" of `not-inflated` over a negated `inflated`).
    # An implied variant ranks below every written-out reading.
    score = 2 * score - (1 if auto_negate else 0) - (2 if implied else 0)
    return CompiledTemplate(predicate, template, negated, pattern, score, tuple(slots), implied,
                            words=frozenset(words))


def _has_copula(template: str) -> bool:
    words = normalise_clause(template).split()
    return any(w in {"is", "are", "was", "were"} for w in words) or "has been" in " ".join(words)


def _is_negative(template: str) -> bool:
    text = " " + normalise_clause(template) + " "
    return any(f" {p} " in text for p in _TEMPLATE_NEGATED)


def _without_copula(template: str) -> tuple[str, str] | None:
    """Return the template with its first copula left out, and with a bare "not" in its place.

    None when it has no copula, or when nothing but slots would be left ("{0} is {1}" would read
    any two names as a fact).
    """
    words = normalise_clause(template).split()
    for i in range(len(words)):
        for phrase in sorted(_TEMPLATE_COPULA, key=lambda p: -len(p.split())):
            size = len(phrase.split())
            if words[i:i + size] != phrase.split():
                continue
            before, after = words[:i], words[i + size:]
            rest = " ".join(before + after)
            if not any(ch.isalpha() for ch in _SLOT_TOKEN.sub("", rest)):
                return None
            return rest, " ".join([*before, "not", *after])
    return None


COUNTED_SLOT = (
    r"(?:\d+|" + "|".join(NUMBER_WORDS) + r")\s+[a-z][a-z0-9\-]*(?:\s+[a-z][a-z0-9\-]*)*?"
)
"""What a count template's slot captures: a number and a noun phrase ("3 dispensers")."""


_PARTICIPLE = re.compile(r"^\{(\d+)\}\s+(?:is|are|has\s+been|have\s+been)\s+(?P<done>[a-z]{3,}ed)$")


def _commands(template: str) -> tuple[str, ...]:
    """The commands a one-slot participle template implies: "{0} has been visited" → "visit
    {0}" (the verb's stems: visit-ed, use-d, stop-p-ed); () for any other template."""
    match = _PARTICIPLE.match(normalise_clause(template))
    if match is None:
        return ()
    done, slot = match.group("done"), "{" + match.group(1) + "}"
    stems = {done[:-2], done[:-1]} | ({done[:-3]} if done[-3] == done[-4] else set())
    return tuple(f"{stem} {slot}" for stem in sorted(stems))


def _names_pattern(vocab: Vocabulary) -> str:
    """A slot of object names only: "Your goal is to visit places" names no place to visit."""
    nouns = "|".join(re.escape(n) for n in sorted(vocab.nouns, key=lambda n: (-len(n), n)))
    item = f"(?!(?:{nouns}|all|each|every|both|the)(?:\\s|,|$)){ITEM}" if nouns else ITEM
    return f"{item}(?:{_SEPARATOR}{item})*"


def compile_templates(spec: DomainSpec, vocab: Vocabulary) -> tuple[CompiledTemplate, ...]:
    """Compile every predicate template (and its automatic negation) of a domain's glossary."""
    slot = slot_pattern(vocab)
    one = item_pattern(vocab)
    names = _names_pattern(vocab)
    compiled: list[CompiledTemplate] = []
    for name in sorted(spec.glossary.predicates):
        gloss = spec.glossary.predicates[name]
        for template in gloss.count_templates:
            plain = _compile(name, template, COUNTED_SLOT, negated=False, auto_negate=False)
            compiled.append(replace(plain, counts=True))
        for template in gloss.templates:
            compiled.append(_compile(name, template, slot, negated=False, auto_negate=False, one=one))
            for command in _commands(template):
                # Below the written-out readings and the copula-less ones.
                plain = _compile(name, command, names, negated=False, auto_negate=False)
                compiled.append(replace(plain, score=plain.score - 3, command=True))
            if _has_copula(template) and not _is_negative(template):
                compiled.append(_compile(name, template, slot, negated=True, auto_negate=True, one=one))
                implied = _without_copula(template)
                if implied is not None:
                    compiled.append(_compile(name, implied[0], slot, negated=False,
                                             auto_negate=False, implied=True, one=one))
                    compiled.append(_compile(name, implied[1], slot, negated=True,
                                             auto_negate=False, implied=True, one=one))
        for template in gloss.templates:
            for wording in attribute_wordings(normalise_clause(template)):
                # Below the written-out readings: a template worded so itself wins.
                for negated in (False, True) if _has_copula(wording) else (False,):
                    plain = _compile(name, wording, slot, negated=negated, auto_negate=negated,
                                     one=one)
                    compiled.append(replace(plain, score=plain.score - 1))
        for template in gloss.negated_templates:
            compiled.append(_compile(name, template, slot, negated=True, auto_negate=False, one=one))
    numbered_types = {t for t, g in spec.glossary.types.items() if g.numerals is not None}
    numbered = {
        name: frozenset(i for i, allowed in enumerate(sig.arg_types) if numbered_types & set(allowed))
        for name, sig in spec.model.predicates.items()
    }
    return tuple(replace(c, numbered=numbered[c.predicate]) if numbered.get(c.predicate) else c
                 for c in compiled)


def _slot_ok(text: str, numbered: bool, properties: frozenset[str], names: frozenset[str]) -> bool:
    for item in split_items(text):
        if item in names:
            continue  # the task declares it ("The blocks are a, b and c"): a name, no article
        words = item.split()
        head = words[-1] if words else ""
        if (not head or head in STOP_WORDS or (head.isdigit() and not (numbered and len(words) == 1))
                or (len(words) == 1 and head in properties)):
            return False
    return True


_PROPERTY = re.compile(r"^\{\d+\}\s+(?:is|are|has\s+been|have\s+been)(?:\s+not)?\s+(?P<word>[a-z][a-z\-]*)$")


def property_words(templates: tuple[CompiledTemplate, ...]) -> frozenset[str]:
    """The words a template states a property with ("{0} is clear"): never an object's name, so
    "b1 and b2 are on the table and clear" is not ``on`` of b1 and "clear"."""
    found = (_PROPERTY.match(normalise_clause(t.template)) for t in templates if not t.counts)
    return frozenset(m.group("word") for m in found if m is not None)


def match_clause(
    templates: tuple[CompiledTemplate, ...], clause: str, *, implied: bool = False,
    goal: bool = False, properties: frozenset[str] = frozenset(),
    names: frozenset[str] = frozenset(),
) -> list[TemplateMatch]:
    """Return the best-scoring template matches of a normalised clause (maybe several).

    ``implied`` lets the copula-less variants read it: for a goal clause right after a cue;
    ``goal`` lets the commands derived from participles read it; a slot item that is one of
    ``properties`` (``property_words``) is no name; one of ``names`` (what the task declares) is
    a name even where it is an English word ("a is on b").
    """
    found: list[TemplateMatch] = []
    tokens = frozenset(clause.split())
    for compiled in templates:
        if (compiled.implied and not implied) or compiled.counts or (compiled.command and not goal):
            continue
        if not compiled.words <= tokens:
            continue
        m = compiled.pattern.match(clause)
        if m is None:
            continue
        captured = [m.group(i + 1) for i in range(len(compiled.slots))]
        if not all(_slot_ok(c, compiled.slots[k] in compiled.numbered, properties, names)
                   for k, c in enumerate(captured)):
            continue
        by_arg = [""] * len(compiled.slots)
        for position, arg in enumerate(compiled.slots):
            by_arg[arg] = captured[position]
        found.append(
            TemplateMatch(compiled.predicate, compiled.negated, tuple(by_arg), compiled.score,
                          compiled.template)
        )
    if not found:
        return []
    best = max(f.score for f in found)
    return [f for f in found if f.score == best]


__all__ = [
    "CompiledTemplate",
    "TemplateMatch",
    "compile_templates",
    "has_or",
    "match_clause",
    "normalise_clause",
    "property_words",
    "split_items",
]
