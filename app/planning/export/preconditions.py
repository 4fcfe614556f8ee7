"""Split a ground precondition, as the validator renders it, into the conditions a step checks.

The validator renders a ground precondition in PDDL (``(and (on b1 b3) (clear b1))``). A robot
checks it one conjunct at a time, so nested ``and`` are flattened; each conjunct is a literal
(``(clear b1)``, ``(not (on b1 b2))``, ``(= a b)``) or, for ``or``/``forall``/``exists``, one
compound condition kept in PDDL.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from app.planning.model.pddl import Atom, Literal

_TOKEN = re.compile(r"\(|\)|[^\s()]+")

Sexp = str | list["Sexp"]


@dataclass(frozen=True)
class CompoundCondition:
    """A precondition part richer than a literal (``or``, ``forall``, ``exists``), in PDDL."""

    pddl: str

    def __str__(self) -> str:
        return self.pddl


Condition = Literal | CompoundCondition
"""One conjunct of a ground precondition."""


def _read(text: str) -> Sexp:
    tokens = _TOKEN.findall(text)
    stack: list[list[Sexp]] = [[]]
    for token in tokens:
        if token == "(":
            stack.append([])
        elif token == ")":
            if len(stack) < 2:
                raise ValueError(f"unbalanced precondition text: {text!r}")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(token)
    if len(stack) != 1 or len(stack[0]) != 1:
        raise ValueError(f"not one precondition: {text!r}")
    return stack[0][0]


def _render(sexp: Sexp) -> str:
    if isinstance(sexp, str):
        return sexp
    return "(" + " ".join(_render(part) for part in sexp) + ")"


def _atom(sexp: Sexp) -> Atom | None:
    if isinstance(sexp, list) and sexp and all(isinstance(part, str) for part in sexp):
        head, *args = (str(part) for part in sexp)
        if head not in {"and", "or", "not", "forall", "exists", "when", "imply"}:
            return Atom(head, tuple(args))
    return None


def _condition(sexp: Sexp) -> Condition:
    atom = _atom(sexp)
    if atom is not None:
        return Literal(atom)
    if isinstance(sexp, list) and len(sexp) == 2 and sexp[0] == "not":
        inner = _atom(sexp[1])
        if inner is not None:
            return Literal(inner, negated=True)
    return CompoundCondition(_render(sexp))


def _conjuncts(sexp: Sexp) -> list[Sexp]:
    if isinstance(sexp, list) and sexp[:1] == ["and"]:
        return [c for part in sexp[1:] for c in _conjuncts(part)]
    return [sexp]


def split_precondition(text: str) -> tuple[Condition, ...]:
    """Return the conjuncts of a rendered ground precondition, nested ``and`` flattened, in order,
    each once; the empty conjunction ``(and)`` (no precondition) gives none."""
    return tuple(dict.fromkeys(_condition(part) for part in _conjuncts(_read(text))))
