"""Shared pieces of the Level-3 diagnosis: the level, capped subject lists, small helpers."""

from __future__ import annotations

from collections.abc import Sequence
from collections.abc import Set as AbstractSet

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, Literal, ParsedTask

LEVEL = 3


def _listed(items: Sequence[str], limit: int) -> tuple[tuple[str, ...], str]:
    """Cap a subject list; the suffix says how many were left out."""
    shown = tuple(items[:limit])
    left = len(items) - len(shown)
    return shown, (f" (and {left} more)" if left else "")


def capped_diagnostic(
    code: str, message: str, subject: Sequence[str], limit: int, severity: Severity
) -> Diagnostic:
    shown, more = _listed(subject, limit)
    return Diagnostic(
        level=LEVEL, code=code, message=message + more, severity=severity, subject=shown
    )


def object_types(task: ParsedTask) -> dict[str, str]:
    return {**task.domain.constants, **task.problem.objects}


def holds(lit: Literal, state: AbstractSet[Atom]) -> bool:
    """Tell whether a literal holds in a state (equality holds between equal names only)."""
    equality = lit.atom.predicate == "="
    true = len(set(lit.atom.args)) == 1 if equality else lit.atom in state
    return true != lit.negated


def parse_atom(text: str) -> Atom:
    """Read back an atom this package wrote, ``(on b1 b2)``."""
    predicate, *args = text.strip().removeprefix("(").removesuffix(")").split()
    return Atom(predicate, tuple(args))
