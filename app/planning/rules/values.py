"""Numeric facts (action costs) read with the glossary's function templates: "the road from
{0} to {1} is {2} long" reads "The road from l1 to l2 is 5 long" as ``(= (road-length l1 l2)
5)``. A sentence that such templates read whole, alone or several joined by commas and "and",
states those values and nothing else; any other sentence is left to the fact reader. Goal
sentences are never read so: a goal on a number is no classical goal, and stays unread.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from app.planning.domains.glossary import template_slots
from app.planning.domains.spec import DomainSpec
from app.planning.model.extraction import Number
from app.planning.rules.sentences import Sentence
from app.planning.rules.templates import normalise_clause

_SLOT = re.compile(r"\{(\d+)\}")
_NAME = r"([a-z0-9][a-z0-9_\-]*)(?![a-z0-9_\-])"
_VALUE = r"(\d+(?:\.\d+)?)(?![\d.])"
_SEPARATOR = re.compile(r"\s*(?:,\s*(?:and\s+)?|;\s*|\s+and\s+)")
_COPULA = {"is": r"(?:is|are|was|equals)", "are": r"(?:are|is)"}


@dataclass(frozen=True)
class ValueTemplate:
    function: str
    pattern: re.Pattern[str]
    slots: tuple[int, ...]
    """The argument index each capture group fills, in order; the arity is the value's."""
    arity: int


def _compile(function: str, template: str, arity: int) -> ValueTemplate:
    text = normalise_clause(template)
    regex: list[str] = []
    for index, part in enumerate(_SLOT.split(text)):
        if index % 2 == 1:
            regex.append(_VALUE if int(part) == arity else _NAME)
            continue
        for word in part.split():
            if word in ("the", "a", "an"):
                regex.append(r"(?:(?:the|a|an)\s+)?")
            else:
                regex.append(_COPULA.get(word, re.escape(word)))
    joined = ""
    for piece in regex:
        # A comma sticks to the slot before it: "the send cost of {0}, {1} and {2} is {3}".
        if joined and not joined.endswith(r"\s+)?"):
            joined += r"\s*" if piece == re.escape(",") else r"\s+"
        joined += piece
    slots = tuple(template_slots(template))
    return ValueTemplate(function, re.compile(joined), slots, arity)


def compile_value_templates(spec: DomainSpec) -> tuple[ValueTemplate, ...]:
    """Every function template of the glossary, most literal first (longest text)."""
    compiled = [
        _compile(name, template, spec.model.function_sigs[name].arity)
        for name, gloss in sorted(spec.glossary.functions.items())
        if name in spec.model.function_sigs for template in gloss.templates
    ]
    return tuple(sorted(compiled, key=lambda t: -len(t.pattern.pattern)))


def _number(template: ValueTemplate, match: re.Match[str]) -> Number:
    args = [""] * template.arity
    value = 0.0
    for position, slot in enumerate(template.slots):
        captured = match.group(position + 1)
        if slot == template.arity:
            value = float(captured)
        else:
            args[slot] = captured
    return Number(template.function, tuple(args), value)


def _read_from(templates: Sequence[ValueTemplate], clause: str, start: int) -> list[Number] | None:
    """The values ``clause[start:]`` states, read whole, or None."""
    for template in templates:
        match = template.pattern.match(clause, start)
        if match is None:
            continue
        number = _number(template, match)
        if match.end() == len(clause):
            return [number]
        joint = _SEPARATOR.match(clause, match.end())
        rest = _read_from(templates, clause, joint.end()) if joint else None
        if rest is not None:
            return [number, *rest]
    return None


def read_values(templates: Sequence[ValueTemplate], sentences: Sequence[Sentence]
                ) -> tuple[dict[int, list[Number]], tuple[Sentence, ...]]:
    """The values each sentence states, by sentence index, and the sentences left to read."""
    if not templates:
        return {}, tuple(sentences)
    found: dict[int, list[Number]] = {}
    rest: list[Sentence] = []
    for sentence in sentences:
        clause = normalise_clause(sentence.body)
        numbers = None if sentence.goal or not clause else _read_from(templates, clause, 0)
        if numbers is None:
            rest.append(sentence)
        else:
            found[sentence.index] = numbers
    return found, tuple(rest)
