"""Level-1 checks: deterministic validation and normalisation of an extraction (no LLM).

Every fix is recorded as a diagnostic (code, message, subject). Fixes are applied only where the
result is unambiguous; what cannot be fixed is reported with severity ``error`` and left for the
slow system. The output extraction only ever holds PDDL-safe names, declared predicates with the
right arity, and objects with declared types, so the mapper can always write valid PDDL.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from app.planning.check.context import CheckContext, diagnostic
from app.planning.check.facts import check_args, check_facts, check_goal
from app.planning.check.numbers import check_numbers
from app.planning.check.objects import check_objects, note_inferred
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.errors import ExtractionFormatError
from app.planning.model.extraction import SECTIONS, Extraction, ObjectDecl
from app.planning.model.pddl import DomainModel

MAX_OBJECTS = 500
MAX_FACTS = 5000

_OBJECT_KEYS = {"name", "type"}
_FACT_KEYS = {"predicate", "args", "negated"}
_NUMBER_KEYS = {"function", "args", "value"}


@dataclass(frozen=True)
class CheckResult:
    extraction: Extraction
    diagnostics: tuple[Diagnostic, ...]
    renamed: Mapping[str, str]
    """Original (normalised) name → PDDL-safe name, for names that had to be rewritten."""

    @property
    def ok(self) -> bool:
        """True when nothing of severity ``error`` remains."""
        return not any(d.severity is Severity.ERROR for d in self.diagnostics)


def _unknown_keys(data: Any) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    if not isinstance(data, Mapping):
        return found
    for key in sorted(str(k) for k in data if k not in SECTIONS):
        found.append(
            diagnostic("unknown_key", f"ignored unknown top-level key '{key}'", Severity.INFO, key))
    sections = (("objects", _OBJECT_KEYS), ("init", _FACT_KEYS), ("goal", _FACT_KEYS),
                ("numbers", _NUMBER_KEYS))
    for section, allowed in sections:
        items = data.get(section)
        if not isinstance(items, list):
            continue
        for i, item in enumerate(items):
            # The set difference is the common case's whole cost: no unknown keys at all.
            if isinstance(item, Mapping) and (unknown := item.keys() - allowed):
                for key in sorted(str(k) for k in unknown):
                    found.append(
                        diagnostic("unknown_key", f"ignored unknown key '{key}' in {section}[{i}]",
                                   Severity.INFO, f"{section}[{i}].{key}")
                    )
    return found


def check_extraction(model: DomainModel, data: Any) -> CheckResult:
    """Check and normalise an extraction (raw JSON or ``Extraction``) against a domain.

    Raises ``ExtractionFormatError`` only when the input is not shaped like an extraction at all.
    """
    diagnostics: list[Diagnostic] = []
    if isinstance(data, Extraction):
        extraction = data
    else:
        diagnostics.extend(_unknown_keys(data))
        extraction = Extraction.from_json(data)
    if len(extraction.objects) > MAX_OBJECTS:
        raise ExtractionFormatError(
            f"the extraction declares {len(extraction.objects)} objects; the limit is {MAX_OBJECTS}"
        )
    if len(extraction.init) + len(extraction.goal) + len(extraction.numbers) > MAX_FACTS:
        raise ExtractionFormatError(f"the extraction has more than {MAX_FACTS} facts")
    return _check(CheckContext(model, diagnostics), extraction)


def _check(ctx: CheckContext, extraction: Extraction) -> CheckResult:
    every_name = [o.name for o in extraction.objects] + [
        a for f in (*extraction.init, *extraction.goal) for a in f.args
    ] + [a for n in extraction.numbers for a in n.args]
    ctx.namer.reserve(every_name)
    init = check_facts(ctx, extraction.init, "init")
    goal = check_facts(ctx, extraction.goal, "goal")
    objects = check_objects(ctx, extraction.objects, init + goal)
    note_inferred(ctx)
    init, goal = check_args(ctx, objects, init, "init"), check_args(ctx, objects, goal, "goal")
    dropped = ctx.dropped.get("goal", 0)
    if dropped and goal:
        # What is left is a smaller task, not the one asked for: no repair may plan it as is.
        ctx.note("goal_facts_dropped",
                 f"{dropped} goal fact(s) could not be kept (see above); the goal left is "
                 "not the goal extracted", Severity.ERROR)
    check_goal(ctx, init, goal)
    numbers = check_numbers(ctx, objects, init, extraction.numbers)
    renamed = {k: v for k, v in ctx.namer.mapping.items() if k != v}
    ordered = tuple(ObjectDecl(n, t) for n, t in objects.items())
    return CheckResult(
        Extraction(objects=ordered, init=tuple(init), goal=tuple(goal), numbers=tuple(numbers)),
        tuple(ctx.diagnostics),
        renamed,
    )
