"""Counted objects as a series named the way the worked example names them (``naming``): a count
whose objects the text names the start of is completed ("4 shot glasses" and only shot1 ..
shot3 named: shot4 too), and a count template pairs two counts by index ("3 dispensers for 3
ingredients": dispenser1 with ingredient1, ...). Names that do not fit the series are left to
``objects.count_checks`` to report; nothing is guessed."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import DomainModel
from app.planning.rules.declarations import CountDecl
from app.planning.rules.implied import Namer
from app.planning.rules.naming import phrase_key
from app.planning.rules.object_types import ROOT, fits
from app.planning.rules.objects import MAX_COUNTED_OBJECTS, TaskObjects, diagnostic
from app.planning.rules.reader import Item, Reader
from app.planning.rules.sentences import read_sentences
from app.planning.rules.settling import Chosen
from app.planning.rules.templates import TemplateMatch


def count_sizes(objects: TaskObjects) -> dict[str, tuple[str, int]]:
    """Every counted noun phrase: its type (``object`` for a noun the glossary does not know)
    and count (the largest, where the text counts it again)."""
    sizes: dict[str, tuple[str, int]] = {n: (ROOT, c) for n, c in objects.untyped_counts.items()}
    for decl, _ in objects.counted:
        if decl.type_name is None:
            continue
        key = phrase_key(decl.noun, objects.vocab)
        _, known = sizes.get(key, (decl.type_name, 0))
        sizes[key] = (decl.type_name, max(known, decl.count))
    return sizes


def text_counts(reader: Reader, text: str) -> dict[str, tuple[str, int]]:
    """``count_sizes`` of a text's counts, read the way the extractor reads them."""
    objects = TaskObjects(reader.vocab)
    for sentence in read_sentences(text):
        for piece in reader.read(sentence) or ():
            if isinstance(piece, CountDecl):
                objects.declare(piece, sentence, [])
    return count_sizes(objects)


def _series(namer: Namer, key: str, size: int) -> list[str] | None:
    if size > MAX_COUNTED_OBJECTS:
        return None
    names = [namer(key, i) for i in range(1, size + 1)]
    return None if any(n is None for n in names) else [n for n in names if n is not None]


def complete_series(
    objects: TaskObjects, types: dict[str, str], model: DomainModel, namer: Namer,
    diagnostics: list[Diagnostic],
) -> None:
    """Name the rest of a count whose named objects are all of its series (the first of them,
    or any: "3 shot glasses" and shot3, shot1 named leave shot2)."""
    sizes = count_sizes(objects)
    listed = {phrase_key(d.noun, objects.vocab) for d, _ in objects.counted if d.names}
    for key, (type_name, size) in sizes.items():
        # Several phrases of one type (flat and intact tyres): whose the named ones are is not
        # said; a count listing its names ("4 shot glasses: shot1, shot2") is the text's own.
        # A noun the glossary does not know is spelled out where it is read (``untyped``).
        if key in listed or type_name == ROOT or sum(t == type_name for t, _ in sizes.values()) != 1:
            continue
        named = [n for n in objects.order if fits(model, types[n], (type_name,))]
        series = _series(namer, key, size)
        # An object only known as a wider kind ("glass_c" a container) may be one of them.
        wider = any(t not in (type_name, ROOT) and fits(model, type_name, (t,)) for t in types.values())
        if not named or len(named) >= size or series is None or wider:
            continue
        if not set(named) <= set(series):
            continue
        rest = [n for n in series if n not in named]
        if any(n in types for n in rest):
            continue
        for name in rest:
            objects.declared[name] = type_name
            objects.mention(name)
            types[name] = type_name
        if key in objects.members:
            objects.members[key] += tuple(rest)
        diagnostics.append(
            diagnostic("count_completed", f"the text counts {size} {objects.count_nouns[type_name]} "
                       f"and names {', '.join(named)}, of the series the domain's example names "
                       f"them by; added {', '.join(rest)}", Severity.INFO, *rest)
        )


def count_facts(
    objects: TaskObjects, types: Mapping[str, str], model: DomainModel, namer: Namer,
    diagnostics: list[Diagnostic],
) -> list[Chosen]:
    """The facts count templates state, the i-th object of each count with one another."""
    found: list[Chosen] = []
    for fact, sentence in objects.count_facts:
        counted = ", ".join(f"{c} {n}" for c, n in zip(fact.counts, fact.nouns, strict=True))
        if len(set(fact.counts)) != 1:
            diagnostics.append(
                diagnostic("count_facts_unpaired", f"'{sentence.text}' counts {counted}: which goes "
                           f"with which is not said; no {fact.predicate} facts are read from it",
                           Severity.WARNING, sentence.text)
            )
            continue
        signature = model.predicates[fact.predicate].arg_types
        columns = [_series(namer, phrase_key(n, objects.vocab), fact.counts[0]) for n in fact.nouns]
        if any(
            column is None or any(
                n not in types or not fits(model, types[n], (type_name,))
                or not fits(model, types[n], allowed) for n in column
            )
            for column, type_name, allowed in zip(columns, fact.type_names, signature, strict=True)
        ):
            diagnostics.append(
                diagnostic("count_facts_unnamed", f"'{sentence.text}' pairs {counted}, but not "
                           "all of them are named as the domain's example names a count; no "
                           f"{fact.predicate} facts are read from it", Severity.WARNING,
                           sentence.text)
            )
            continue
        pairs = list(zip(*(c for c in columns if c is not None), strict=True))
        matches = tuple(TemplateMatch(fact.predicate, False, args, 0, fact.template) for args in pairs)
        slots = tuple(tuple((Item(name=a),) for a in args) for args in pairs)
        found.append(Chosen(replace(sentence, goal=False), matches, slots))
    return found
