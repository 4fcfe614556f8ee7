"""Step 5 of the rule extractor: objects the text only counts ("2 hubs") or implies ("each robot
has a left gripper") named by the namings learned from the worked example (``naming``,
``parts``), the one object a bare noun stands for, and the facts a counted modifier states."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import replace

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import DomainModel
from app.planning.rules.declarations import PartsDecl
from app.planning.rules.naming import Counted, phrase_key
from app.planning.rules.object_types import ROOT, fits
from app.planning.rules.objects import MAX_COUNTED_OBJECTS, TaskObjects, diagnostic, slot_items
from app.planning.rules.parts import PartNaming
from app.planning.rules.reader import Reader
from app.planning.rules.settling import Chosen
from app.planning.rules.templates import match_clause

_NUMBERED_NAME = re.compile(r"^(?P<before>.*?\D)(?P<number>\d+)(?P<after>\D*)$")
_SINGLE_WORD = re.compile(r"^[a-z][a-z0-9_\-]*$")
Namer = Callable[[str, int], str | None]
"""(noun phrase key, index from 1) → the name of a counted object the text does not name; for
one key it names every index or none."""


def name_parts(
    parts_decls: list[PartsDecl], namings: tuple[PartNaming, ...], objects: TaskObjects,
    types: Mapping[str, str], model: DomainModel, diagnostics: list[Diagnostic],
) -> dict[str, list[str]]:
    """Create the implied parts of every owner; return owner → its parts."""
    parts: dict[str, list[str]] = {}
    for decl in parts_decls:
        naming = next(
            (n for n in namings
             if n.owner_type == decl.owner_type and n.part_type == decl.part_type), None,
        )
        owners = [n for n in objects.order if fits(model, types.get(n, ROOT), (decl.owner_type,))]
        for owner in owners:
            for modifier in decl.modifiers:
                pattern = None if naming is None else naming.patterns.get(modifier)
                name = None if pattern is None else pattern.name(owner)
                if name is None:
                    diagnostics.append(
                        diagnostic("unnamed_parts", f"the text says each {decl.owner_type} has a "
                                   f"{modifier} {decl.part_type}, but the domain's example shows no "
                                   f"naming for it (owner '{owner}')", Severity.WARNING, owner)
                    )
                    continue
                objects.declared.setdefault(name, decl.part_type)
                objects.mention(name)
                if name not in parts.setdefault(owner, []):
                    parts[owner].append(name)
    return parts


def name_by_nouns(
    chosen: list[Chosen], objects: TaskObjects, types: dict[str, str], model: DomainModel,
    unread_words: frozenset[str] = frozenset(),
) -> None:
    """Let "the boot" name the one object of its type when the text names none otherwise.

    A text with a single thing of a kind often calls it by its noun alone ("The boot is closed",
    "connected to loadarea"); that noun is then the object's name. Not where an unread sentence
    names one after the noun ("robot1"): the object has a name, only it was not read.
    """
    for reading in chosen:
        for slots in reading.slots:
            for items in slots:
                for item in items:
                    if item.type_name is None or item.every or not _SINGLE_WORD.match(item.word):
                        continue
                    if any(fits(model, t, (item.type_name,)) for t in types.values()):
                        continue
                    if any(fits(model, t, (item.type_name,)) for t in model.constants.values()):
                        continue
                    if any(w != item.word and w.startswith(item.word) for w in unread_words):
                        continue
                    objects.declared.setdefault(item.word, item.type_name)
                    objects.mention(item.word)
                    types[item.word] = item.type_name


def derivable_names(
    objects: TaskObjects, types: Mapping[str, str], model: DomainModel, namer: Namer
) -> frozenset[str]:
    """Every name the text's counts give their objects, also where the text names some of them
    itself: by the domain's naming rule, else by the one numbered pattern the named ones follow
    ("4 shot glasses" and shot1 .. shot3 named: shot4 too; numbered from 0 when one is)."""
    names: set[str] = set()
    # A count no larger than one already read for its noun gives a subset of that one's names.
    done: dict[tuple[str, str | None], int] = {}
    numbered_of: dict[str, tuple[int, list[re.Match[str]]]] = {}
    for decl, _ in objects.counted:
        key = phrase_key(decl.noun, objects.vocab)
        if decl.count > MAX_COUNTED_OBJECTS or decl.count <= done.get((key, decl.type_name), 0):
            continue
        done[(key, decl.type_name)] = decl.count
        by_rule = [n for i in range(1, decl.count + 1) if (n := namer(key, i)) is not None]
        names.update(by_rule)
        if by_rule or decl.type_name is None:
            continue
        if decl.type_name not in numbered_of:
            named = [n for n in objects.order if fits(model, types[n], (decl.type_name,))]
            numbered_of[decl.type_name] = (len(named), [
                m for n in named if (m := _NUMBERED_NAME.match(n)) is not None])
        count_named, numbered = numbered_of[decl.type_name]
        shapes = {(m.group("before"), m.group("after")) for m in numbered}
        if len(numbered) != count_named or len(shapes) != 1 or count_named >= decl.count:
            continue
        before, after = shapes.pop()
        first = 0 if any(int(m.group("number")) == 0 for m in numbered) else 1
        names.update(f"{before}{i}{after}" for i in range(first, first + decl.count))
    return frozenset(names)


def name_counted(
    objects: TaskObjects, types: dict[str, str], model: DomainModel, namer: Namer
) -> dict[str, Counted]:
    """Create the objects of counts whose type the text names no object of, where ``namer``
    knows how; return them by noun phrase key."""
    named = set(types.values())
    created: dict[str, Counted] = {}
    for decl, _ in objects.counted:
        assert decl.type_name is not None
        key = phrase_key(decl.noun, objects.vocab)
        if decl.names or key in created or any(fits(model, t, (decl.type_name,)) for t in named):
            continue
        # An object only known as a wider kind ("glass_a" a container) may be one of them.
        if any(t not in (decl.type_name, ROOT) and fits(model, decl.type_name, (t,)) for t in named):
            continue
        # No name for the first: this count is passed over below, whatever its size.
        if decl.count > MAX_COUNTED_OBJECTS or namer(key, 1) is None:
            continue
        names = [namer(key, i) for i in range(1, decl.count + 1)]
        if not names or any(n is None or n in types for n in names):
            continue
        ready = tuple(n for n in names if n is not None)
        for name in ready:
            objects.declared[name] = decl.type_name
            objects.mention(name)
            types[name] = decl.type_name
        objects.members[key] = ready
        created[key] = Counted(decl.type_name, ready)
    return created


def modifier_facts(
    reader: Reader, objects: TaskObjects, counted: Mapping[str, Counted]
) -> list[Chosen]:
    """Read a counted phrase's modifier as a fact of its objects: "2 intact tyres" are intact.

    The modifier is what precedes a noun of the same type ("intact" + "tyres"); it counts only
    when "<object> is <modifier>" reads as exactly one predicate's fact.
    """
    found: list[Chosen] = []
    # A repeated count states the same facts again, later: the first one's stand.
    read: set[tuple[str, tuple[str, ...]]] = set()
    for decl, sentence in objects.counted:
        key = phrase_key(decl.noun, objects.vocab)
        members = decl.names or (counted[key].names if key in counted else ())
        words = decl.noun.split()
        modifier = next(
            (" ".join(words[:cut]) for cut in range(1, len(words))
             if (tail := objects.vocab.nouns.get(" ".join(words[cut:]))) is not None
             and tail.type_name == decl.type_name),
            None,
        )
        if modifier is None or not members or (modifier, members) in read:
            continue
        read.add((modifier, members))
        for member in members:
            matches = match_clause(reader.templates, f"{member} is {modifier}")
            if len({m.predicate for m in matches}) != 1 or any(m.negated for m in matches):
                continue
            plain = replace(sentence, goal=False)
            found.append(Chosen(plain, (matches[0],), (slot_items(objects, matches[0]),)))
    return found


def merge_in_text_order(chosen: list[Chosen], more: list[Chosen]) -> list[Chosen]:
    """Put facts read from declarations among the others in text order."""
    return sorted([*chosen, *more], key=lambda c: c.sentence.index)

