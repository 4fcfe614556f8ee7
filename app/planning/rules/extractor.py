"""The offline rule-based extractor: plainly worded task text → extraction JSON, no LLM.

It is the service's embedded default when no fast LLM is configured, a real baseline driven only
by the domain's glossary and schema, so it works for any domain whose glossary is written the way
its tasks are worded. The steps, one function each in ``_run`` (the modules of ``rules`` named):

1. split the text into sentences and mark the goal part (``sentences``); spell out "all balls"
   where the text counts a noun the glossary does not know (``untyped``), and a pronoun that
   can only mean the names the sentence before opens with (``pronouns``);
2. read each sentence as object declarations (``declarations``) or as facts by matching the
   predicate templates (``templates``); a sentence no reading covers whole is split at its
   commas and "and"s into clauses that are read one by one (``reader``);
3. gather the objects: declared ones, and every name a fact mentions (``objects``); type them
   from declarations, predicate signatures and their names (``object_types``); a count alone
   never invents names;
4. settle sentences that several predicates' templates read alike ("robot1 is in room1":
   ``at-robby`` or ``at``) by the argument types, surest first (``settling``);
5. name objects the text only counts ("2 hubs") and implied parts ("each robot has a left
   gripper ...") as the worked example does (``implied``, ``naming``, ``parts``), and the rest
   of a count whose start the text names (``series``); a counted noun phrase with a modifier
   the glossary reads as a fact ("2 intact tyres") states it, as does a count template ("3
   dispensers for 3 ingredients");
6. expand quantified slots over the objects ("the robots' grippers"); two slots that range over
   as many objects each pair them up in order ("The nuts are tight on the hubs") (``expansion``);
7. add what the glossary says holds without being said: numbered objects that follow each other
   (``chains``), and facts that hold unless the text says otherwise (``defaults``);
8. account for every sentence of the text: read (with the facts it gave), filler, or unread
   (``accounting``).

Numbers read as the objects of a numbered type ("the height at pos-1-2 is 3": n3), and a
sentence giving the largest one declares them all (``numerals``); a sentence giving a drawn
grid's size is checked against it (``grid_size``).

A sentence it cannot place is reported as a diagnostic, never guessed at. The output order is the
text's order, so the same text always gives the same extraction.

Kept whole (~370 lines): it is the one list of steps; each step's work lives in its own module.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from app.planning.domains.spec import DomainSpec
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Extraction, Fact, Number, ObjectDecl
from app.planning.model.pddl import DomainModel
from app.planning.model.text_cache import TextCache
from app.planning.rules.accounting import UNPLACED_SENTENCE, UNREAD_GOAL_SENTENCE, account_sentences
from app.planning.rules.chains import chain_facts
from app.planning.rules.declarations import CountDecl, PartsDecl, may_declare_words
from app.planning.rules.defaults import default_facts
from app.planning.rules.expansion import expand_facts
from app.planning.rules.grid_size import read_grid_sizes
from app.planning.rules.implied import (
    Namer,
    derivable_names,
    merge_in_text_order,
    modifier_facts,
    name_by_nouns,
    name_counted,
    name_parts,
)
from app.planning.rules.layout import Layout, apply_layout, join_bare_lists, read_layout
from app.planning.rules.naming import Counted, CountNaming, learn_count_naming, placeholder
from app.planning.rules.numerals import Numbering, numbering, read_numbers
from app.planning.rules.object_types import ROOT, infer_type
from app.planning.rules.objects import (
    MAX_COUNTED_OBJECTS,
    TaskObjects,
    count_checks,
    diagnostic,
    slot_items,
)
from app.planning.rules.parts import PartNaming, learn_part_naming
from app.planning.rules.pronouns import spell_pronouns
from app.planning.rules.reader import Piece, Reader, Reading
from app.planning.rules.sentences import Sentence, read_sentences
from app.planning.rules.series import complete_series, count_facts, text_counts
from app.planning.rules.settling import Chosen, TypeKnowledge, refuse_mixed_lists, settle
from app.planning.rules.stated import TaskView
from app.planning.rules.templates import compile_templates
from app.planning.rules.untyped import spell_untyped_counts
from app.planning.rules.values import ValueTemplate, compile_value_templates, read_values
from app.planning.rules.vocabulary import STOP_WORDS, vocabulary

__all__ = ["MAX_COUNTED_OBJECTS", "PREPARED", "RulesResult", "extract_with_rules", "text_names"]


@dataclass(frozen=True)
class RulesResult:
    extraction: Extraction
    diagnostics: tuple[Diagnostic, ...]
    names: frozenset[str] = frozenset()
    """The object names the text gives, as ``text_names`` says: grounding reuses them."""


def extract_with_rules(spec: DomainSpec, text: str, *, known: Extraction | None = None) -> RulesResult:
    """Read a plainly worded task into an extraction, with a diagnostic per unplaced sentence.

    ``known``: initial facts stated elsewhere (an observation): no default contradicts them."""
    return _read(spec, text, known).result


def text_names(spec: DomainSpec, text: str) -> frozenset[str]:
    """Return the object names a task text gives, as this reader sees them: the names it
    states, the names its counts and implied parts get by the domain's naming rule, every
    index of a count included (the text may name some of its objects and count the rest)."""
    return _read(spec, text).result.names


@dataclass(frozen=True)
class _Prepared:
    """What reading any task of one domain needs: the compiled glossary and the naming rules."""

    reader: Reader
    naming: Mapping[str, CountNaming]
    layout: Layout | None
    numbers: Numbering
    parts: tuple[PartNaming, ...]
    """How the worked example names implied parts (learning it was a sixth of a task's read)."""
    values: tuple[ValueTemplate, ...] = ()
    """The function templates: sentences giving costs (``values``)."""


PREPARED: TextCache[_Prepared] = TextCache(max_chars=4_000_000, max_entry_chars=1_000_000)
"""Prepared readers by domain texts: compiling the templates and reading the worked example is
half the cost of one task (barman: 40 of 80 ms under cProfile)."""


def _prepare(spec: DomainSpec) -> _Prepared:
    vocab = vocabulary(spec)
    reader = Reader(vocab, compile_templates(spec, vocab))
    layout = read_layout(spec.yaml_text)
    numbers = numbering(spec)
    # The worked example, read with stand-ins for what it only counts, shows how such objects
    # are named in this domain's tasks.
    bare = _Prepared(reader, {}, layout, numbers, learn_part_naming(spec, vocab),
                     compile_value_templates(spec))
    if not spec.has_example:
        return bare  # no example to learn names from: a count the text does not name is unread
    example = _run(spec, bare, spec.example_task, placeholder)
    naming = learn_count_naming(spec.example_extraction, example.result.extraction,
                                example.counted, text_counts(reader, spec.example_task))
    return replace(bare, naming=naming)


def _read(spec: DomainSpec, text: str, known: Extraction | None = None) -> _Run:
    # Keyed by both texts the spec is read from and its worked example (a spec may be given
    # another one in code); a spec built in code (no texts) is not kept.
    key = (f"{spec.id}\0{spec.pddl_text}\0{spec.yaml_text}\0{spec.example_task}\0"
           f"{spec.example_extraction!r}")
    prepared = (PREPARED.get(key, lambda _: _prepare(spec)) if spec.yaml_text and spec.pddl_text
                else _prepare(spec))
    naming = prepared.naming

    def namer(key: str, index: int) -> str | None:
        pattern = naming.get(key)
        return None if pattern is None else pattern.name(index)

    return _run(spec, prepared, text, namer, known)


@dataclass(frozen=True)
class _Run:
    result: RulesResult
    counted: Mapping[str, Counted] = field(default_factory=dict)
    """The objects created for counts the text does not name, by noun phrase key."""


def _run(spec: DomainSpec, prepared: _Prepared, text: str, namer: Namer,
         known: Extraction | None = None) -> _Run:
    diagnostics: list[Diagnostic] = []
    model = spec.model
    reader, layout, numbers = prepared.reader, prepared.layout, prepared.numbers
    original = read_sentences(text)
    sentences = read_grid_sizes(layout, join_bare_lists(original), diagnostics)  # 1. split
    sentences = apply_layout(layout, sentences, diagnostics)
    sentences = spell_pronouns(spell_untyped_counts(sentences, reader.vocab, namer))
    # A sentence that gives costs states them only: read before any fact reading tries it.
    values, sentences = read_values(prepared.values, sentences)
    names = _declared_words(reader, sentences, known)
    read = read_numbers(numbers, _read_sentences(reader, sentences, names), diagnostics)  # 2. read
    gathered = _gather_objects(reader, read, diagnostics)  # 3. gather
    for given in values.values():
        for value in given:
            for arg in value.args:
                gathered.objects.mention(arg)
    chosen, types = _settle_readings(model, gathered, diagnostics)  # 4. settle
    implied = _name_implied(spec, reader, prepared.parts, gathered, types, chosen, namer,  # 5. name
                            diagnostics)
    objects = gathered.objects
    by_sentence: dict[int, list[Fact]] = {}
    init, goal = expand_facts(model, objects, types, implied.chosen, implied.parts,  # 6. expand
                              diagnostics, by_sentence)
    init, goal = _add_unsaid(spec, TaskView(reader, numbers, model, objects, types),  # 7. unsaid
                             implied.chosen, init, goal, known, diagnostics)
    diagnostics.extend(count_checks(objects, types, model))
    stated: dict[int, list[Fact | Number]] = {i: list(f) for i, f in by_sentence.items()}
    for index, given in values.items():
        stated.setdefault(index, []).extend(given)
    diagnostics.extend(account_sentences(original, read, stated, diagnostics))  # 8. account
    extraction = Extraction(
        objects=tuple(ObjectDecl(n, types[n]) for n in objects.order),
        init=tuple(init),
        goal=tuple(goal),
        numbers=tuple(n for index in sorted(values) for n in values[index]),
    )
    # The names the domain's naming rule gives every counted object count as the text's too.
    names = frozenset(objects.order) | implied.derivable
    return _Run(RulesResult(extraction, tuple(diagnostics), names), implied.counted)


# --- step 2: read ----------------------------------------------------------------------------


def _declared_words(reader: Reader, sentences: tuple[Sentence, ...], known: Extraction | None
                    ) -> frozenset[str]:
    """The names the task (or its observation) declares that are also English words: "a" in
    "The blocks are a, b and c" is then a name in "c is on a", not an article. The domain's
    constants are declared names too ("no" of caldera's booleans, "a" of flashfill's chars)."""
    # A repeated sentence is read once, as in step 2.
    bodies = {s.body: s for s in sentences if may_declare_words(s.body, reader.properties)}
    words = {w for s in bodies.values() for w in reader.declared_words(s)}
    words.update(reader.vocab.constants)
    if known is not None:
        words.update(o.name.lower() for o in known.objects if o.name.lower() in STOP_WORDS)
    return frozenset(words)


def _read_sentences(
    reader: Reader, sentences: tuple[Sentence, ...], names: frozenset[str]
) -> list[tuple[Sentence, list[Piece] | None]]:
    """Each sentence with its pieces, or None where no reading covers it."""
    # A sentence's reading depends only on its wording and marks: a repeated one is read once.
    read: dict[tuple[str, bool, bool], list[Piece] | None] = {}
    found: list[tuple[Sentence, list[Piece] | None]] = []
    for sentence in sentences:
        wording = (sentence.body, sentence.goal, sentence.cue)
        if wording not in read:
            read[wording] = reader.read(sentence, names)
        pieces = read[wording]
        if pieces is not None:
            pieces = [replace(p, sentence=sentence) if isinstance(p, Reading) else p
                      for p in pieces]
        found.append((sentence, pieces))
    return found


# --- step 3: gather --------------------------------------------------------------------------


@dataclass(frozen=True)
class _Gathered:
    objects: TaskObjects
    readings: list[Reading]
    parts_decls: list[PartsDecl]
    unread_words: frozenset[str]
    """The words of the sentences no reading covers: names there are the text's, only unread."""


def _gather_objects(
    reader: Reader, read: list[tuple[Sentence, list[Piece] | None]], diagnostics: list[Diagnostic]
) -> _Gathered:
    """Declare the objects in text order and report the sentences step 2 could not read."""
    vocab = reader.vocab
    objects = TaskObjects(vocab)
    readings: list[Reading] = []
    parts_decls: list[PartsDecl] = []
    unread_cues: list[Sentence] = []
    unread_words: set[str] = set()
    for sentence, pieces in read:
        if pieces is None:
            unread_words.update(_names_in(sentence.text, None))
            if sentence.cue:
                unread_cues.append(sentence)
            elif sentence.goal:
                # A goal read in part is a different task: the plan would be wrong, not partial.
                diagnostics.append(
                    diagnostic(UNREAD_GOAL_SENTENCE, f"could not read the goal sentence "
                               f"'{sentence.text}'; the goal is not understood", Severity.ERROR,
                               sentence.text)
                )
            else:
                diagnostics.append(
                    diagnostic(UNPLACED_SENTENCE, f"could not read '{sentence.text}' as facts "
                               "or objects of this domain", Severity.WARNING, sentence.text)
                )
            continue
        for piece in pieces:
            if isinstance(piece, Reading):
                readings.append(piece)
                for alternative in piece.alternatives:
                    for match in alternative:
                        for items in slot_items(objects, match):
                            for item in items:
                                if item.name is not None:
                                    objects.mention(item.name)
            elif isinstance(piece, PartsDecl):
                parts_decls.append(piece)
            else:
                if (isinstance(piece, CountDecl) and piece.type_name is None
                        and piece.noun not in vocab.constants):
                    diagnostics.append(
                        diagnostic("unknown_noun", f"'{piece.noun}' is not a type noun of this "
                                   f"domain; its count ({piece.count}) is not used",
                                   Severity.INFO, piece.noun)
                    )
                objects.declare(piece, sentence, diagnostics)
    known_names = set(objects.order)
    for sentence in unread_cues:
        # A cue sentence's wording ("Your goal is to move the blocks") states nothing; it is only
        # unplaced when it names objects of the task.
        if _names_in(sentence.body, known_names):
            diagnostics.append(
                diagnostic(UNREAD_GOAL_SENTENCE, f"could not read the goal in "
                           f"'{sentence.text}'; the goal is not understood", Severity.ERROR,
                           sentence.text)
            )
    return _Gathered(objects, readings, parts_decls, frozenset(unread_words))


def _names_in(text: str, known: set[str] | None) -> list[str]:
    return [w for w in re.findall(r"[a-z0-9][a-z0-9_\-]*", text.lower()) if known is None or w in known]


# --- step 4: settle --------------------------------------------------------------------------


def _settle_readings(
    model: DomainModel, gathered: _Gathered, diagnostics: list[Diagnostic]
) -> tuple[list[Chosen], dict[str, str]]:
    """One predicate per reading, then every object's type from all the evidence."""
    objects = gathered.objects
    typing = TypeKnowledge(model, objects)
    chosen = settle(gathered.readings, objects, typing, diagnostics)
    evidence = typing.evidence()
    types: dict[str, str] = {}
    for name in objects.order:
        verdict = infer_type(model, name, evidence)
        types[name] = verdict.type_name
        if verdict.conflict:
            diagnostics.append(
                diagnostic("type_conflict", f"'{name}' fills argument positions no single type "
                           f"fits; typed {verdict.type_name}", Severity.WARNING, name)
            )
    chosen, refused = refuse_mixed_lists(model, chosen, types)
    diagnostics.extend(refused)
    return chosen, types


# --- step 5: name what the text counts or implies --------------------------------------------


@dataclass(frozen=True)
class _Implied:
    chosen: list[Chosen]
    """The settled readings with the facts counted modifiers state, in text order."""
    parts: dict[str, list[str]]
    counted: dict[str, Counted]
    derivable: frozenset[str]


def _name_implied(
    spec: DomainSpec, reader: Reader, part_naming: tuple[PartNaming, ...], gathered: _Gathered,
    types: dict[str, str],
    chosen: list[Chosen], namer: Namer, diagnostics: list[Diagnostic],
) -> _Implied:
    """Create the counted and implied objects (``types`` gains theirs, then every object's)."""
    objects, model = gathered.objects, spec.model
    counted = name_counted(objects, types, model, namer)
    complete_series(objects, types, model, namer, diagnostics)
    derivable = derivable_names(objects, types, model, namer)
    chosen = merge_in_text_order(chosen, modifier_facts(reader, objects, counted)
                                 + count_facts(objects, types, model, namer, diagnostics))
    parts = name_parts(
        gathered.parts_decls, part_naming, objects, types, model,
        diagnostics,
    )
    name_by_nouns(chosen, objects, types, model, gathered.unread_words)
    for name in objects.order:
        types.setdefault(name, objects.declared.get(name, ROOT))
    return _Implied(chosen, parts, counted, derivable)


# --- step 7: what holds without being said ----------------------------------------------------


def _add_unsaid(
    spec: DomainSpec, task: TaskView, chosen: list[Chosen], init: list[Fact], goal: list[Fact],
    known: Extraction | None, diagnostics: list[Diagnostic],
) -> tuple[list[Fact], list[Fact]]:
    """The chains of numbered objects, then the defaults neither the text nor ``known``
    contradicts; what ``known`` states already is not added again."""
    given = list(known.init) if known is not None else []
    chained = chain_facts(spec.glossary, task, init + given, diagnostics)
    more_init, more_goal = default_facts(spec.glossary.defaults, task, chosen, init + chained + given,
                                         goal, diagnostics)
    return init + chained + more_init, goal + more_goal
