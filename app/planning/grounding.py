"""Level 2 grounding: an extraction is about the task it was read from, or it is refused.

A success must mean the task was understood, so every extractor's output (rules, fast LLM, slow
LLM) is held against the text it came from:

- every object is *grounded*: its name occurs in the task text or the observation (equal up to
  case and ``-``/``_``/space), or it is a domain constant, or the domain's naming rule gives it
  to a count in the text ("4 shot glasses" → shot1 .. shot4, as the worked example names them);
- an object named like one of the domain's predicates, types or actions ("at-robby") is refused
  unless the text itself names an object so;
- the extraction covers the text: an object name the text mentions (a name the reader finds, or
  a token shaped like the worked example's names, "b7", "pos-1-2") that the extraction lacks is
  a warning when only the initial state mentions it, an error when a goal sentence does.

Glued and undeclared arguments are refused earlier, by Level 1 (``check``).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

from app.planning.check import MAX_OBJECTS
from app.planning.domains.spec import DomainSpec
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Extraction
from app.planning.model.names import normalise, squash
from app.planning.rules.extractor import text_names
from app.planning.rules.sentences import read_sentences

_WORD = re.compile(r"[^\W_]+")
_TOKEN = re.compile(r"[a-z][a-z0-9_\-]*[a-z0-9]|[a-z]")
_NOT_IN_NAME = r"(?<![\w\-])", r"(?![\w\-])"
_PART_CUT = re.compile(r"[\s_\-]+")
_LISTED = 10
_NUMBER = re.compile(r"(?<![a-z0-9_\-])\d+(?![a-z0-9_\-])", re.IGNORECASE)
_MAX_NUMBER_DIGITS = 4


@dataclass(frozen=True)
class TaskSource:
    """What an extraction must be grounded in: the words it was read from."""

    text: str
    """The task text, with the observation's text when it has one."""
    observed: frozenset[str] = frozenset()
    """Object names a structured observation (facts, a scene graph) states."""
    names: frozenset[str] | None = None
    """The object names the rule reader finds in ``text`` (``text_names``) when they were read
    beforehand (``with_text_names``), else None: grounding reads them."""


def with_text_names(spec: DomainSpec, source: TaskSource) -> TaskSource:
    """``source`` with the names its text gives read now: the fast path reads them while its
    model answers, so that grounding after the answer does not (7 ms a task, perf/RESULTS.md)."""
    return replace(source, names=text_names(spec, source.text))


class _Text:
    """One text, ready for name lookups that tolerate case and ``-``/``_``/space."""

    def __init__(self, text: str) -> None:
        self.lower = text.lower()
        self.words = frozenset(_WORD.findall(self.lower))

    def names(self, name: str) -> bool:
        parts = [p for p in _PART_CUT.split(name.lower()) if p]
        if not parts or not all(p in self.words for p in _WORD.findall(" ".join(parts))):
            return False
        pattern = r"[\s_\-]+".join(re.escape(p) for p in parts)
        before, after = _NOT_IN_NAME
        return re.search(before + pattern + after, self.lower) is not None

    def names_exactly(self, name: str) -> bool:
        """Tell whether the text writes ``name`` itself, separators and all."""
        before, after = _NOT_IN_NAME
        return re.search(before + re.escape(name.lower()) + after, self.lower) is not None


def _d(code: str, message: str, severity: Severity, *subject: str) -> Diagnostic:
    return Diagnostic(level=2, code=code, message=message, severity=severity, subject=subject)


def _listed(names: Iterable[str]) -> str:
    shown = sorted(names)
    more = f" and {len(shown) - _LISTED} more" if len(shown) > _LISTED else ""
    return ", ".join(f"'{n}'" for n in shown[:_LISTED]) + more


def _name_shapes(spec: DomainSpec) -> re.Pattern[str] | None:
    """A pattern for the worked example's numbered names ("b1" → b<digits>), or None."""
    return _shapes_of(tuple(o.name for o in spec.example_extraction.objects))


@functools.lru_cache(maxsize=256)
def _shapes_of(names: tuple[str, ...]) -> re.Pattern[str] | None:
    # Cached: building the pattern was a sixth of grounding a faithful extraction.
    shapes = sorted({
        "".join(r"\d+" if part.isdigit() else re.escape(part)
                for part in re.split(r"(\d+)", name.lower()))
        for name in names if re.search(r"\d", name)
    })
    return re.compile("|".join(f"(?:{s})" for s in shapes)) if shapes else None


def _numeral_names(spec: DomainSpec, text: str) -> frozenset[str]:
    """The names of number objects the text's numbers give: every one from 0 up to the largest
    number it states (a height of 3 needs the levels below it too)."""
    patterns = [t.numerals for t in spec.glossary.types.values() if t.numerals is not None]
    numbers = [int(n) for n in _NUMBER.findall(text) if len(n) <= _MAX_NUMBER_DIGITS]
    if not patterns or not numbers:
        return frozenset()
    top = min(max(numbers), MAX_OBJECTS)  # more than Level 1 would accept
    return frozenset(p.format(k) for p in patterns for k in range(top + 1))


def ground_extraction(
    spec: DomainSpec, extraction: Extraction, source: TaskSource, *,
    renamed: Mapping[str, str] | None = None,
) -> tuple[Diagnostic, ...]:
    """Hold a Level-1-checked extraction against its task; return the grounding diagnostics.

    ``renamed`` is Level 1's original → safe name map: an object is grounded by the name the
    extractor wrote as well as by the safe name it became.
    """
    text = _Text(source.text)
    given = source.names if source.names is not None else text_names(spec, source.text)
    numerals = _numeral_names(spec, source.text)
    constants = {c.lower() for c in spec.model.constants}
    written: dict[str, set[str]] = {}
    for original, safe in (renamed or {}).items():
        written.setdefault(safe, set()).add(original)
    domain_words = {
        **{squash(n): "type" for n in spec.model.types if n != "object"},
        **{squash(n): "action" for n in spec.model.actions},
        **{squash(n): "predicate" for n in spec.model.predicates},
    }
    observed = {normalise(n) for n in source.observed}
    found: list[Diagnostic] = []
    ungrounded: list[str] = []
    for decl in extraction.objects:
        name = decl.name
        spellings = {name, *written.get(name, ())}
        word = domain_words.get(squash(name))
        if word is not None and not any(text.names_exactly(s) for s in spellings):
            found.append(_d(
                "object_named_like_domain_word",
                f"the object '{name}' is named like a {word} of this domain and the text names "
                "no object so; name the objects as the text does", Severity.ERROR, name))
            continue
        if (name in constants or name in given or name in numerals
                or any(s in observed or text.names(s) for s in spellings)):
            continue
        ungrounded.append(name)
    if ungrounded:
        found.append(_d(
            "ungrounded_object",
            f"{_listed(ungrounded)}: not named in the task text or the observation, not a "
            "constant of the domain and not the name of a counted object; use only the objects "
            "the task names", Severity.ERROR, *ungrounded))
    found.extend(_coverage(spec, extraction, source, given, constants))
    return tuple(found)


def _coverage(
    spec: DomainSpec, extraction: Extraction, source: TaskSource, given: frozenset[str],
    constants: set[str],
) -> list[Diagnostic]:
    """Report object names the text mentions that the extraction leaves out."""
    have = {squash(o.name) for o in extraction.objects} | {squash(c) for c in constants}
    shapes = _name_shapes(spec)
    in_goal: dict[str, None] = {}
    in_init: dict[str, None] = {}
    stated = {squash(n): n for n in given}
    # Only names the extraction lacks can be reported: a faithful one looks up none.
    lacking = [n for n in given if squash(n) not in have]
    for sentence in read_sentences(source.text):
        lower = sentence.text.lower()
        tokens = {t for t in _TOKEN.findall(lower) if shapes is not None and shapes.fullmatch(t)
                  and squash(t) not in have}
        if lacking:
            words = _Text(sentence.text)
            tokens.update(n for n in lacking if words.names(n))
        # In the order the sentence names them, so diagnostics do not vary with the hash seed.
        for token in sorted(tokens, key=lambda t: (lower.find(t.lower()), t)):
            (in_goal if sentence.goal else in_init).setdefault(stated.get(squash(token), token))
    for name in sorted(given):
        if squash(name) not in have and name not in in_goal:
            in_init.setdefault(name)
    found: list[Diagnostic] = []
    if in_goal:
        found.append(_d(
            "goal_object_missing",
            f"the goal part of the text names {_listed(in_goal)}, which the extraction does not "
            "declare: the goal is not fully read", Severity.ERROR, *in_goal))
    only_init = [n for n in in_init if n not in in_goal]
    if only_init:
        found.append(_d(
            "object_missing",
            f"the text names {_listed(only_init)}, which the extraction does not declare",
            Severity.WARNING, *only_init))
    return found
