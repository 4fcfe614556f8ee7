"""The extraction: objects, initial facts and goal facts, as the LLM returns them.

See the contract in DESIGN.md. ``Extraction.from_json`` only checks the coarse shape (an object
with lists of objects); everything finer is the Level-1 checker's job, which records each fix.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from app.planning.model.errors import ExtractionFormatError
from app.planning.model.pddl import Atom, Literal, ProblemModel


@dataclass(frozen=True)
class ObjectDecl:
    name: str
    type: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "type": self.type}


@dataclass(frozen=True)
class Fact:
    predicate: str
    args: tuple[str, ...] = ()
    negated: bool = False

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {"predicate": self.predicate, "args": list(self.args)}
        if self.negated:
            data["negated"] = True
        return data

    def atom(self) -> Atom:
        return Atom(self.predicate, self.args)

    def __str__(self) -> str:
        text = "(" + " ".join((self.predicate, *self.args)) + ")"
        return f"(not {text})" if self.negated else text


@dataclass(frozen=True)
class Extraction:
    """What an extractor read from a task: its objects, initial facts and goal facts, in the
    extraction JSON's shape (``from_json``/``to_json``); Level 1 checks it, the mapper turns it
    into problem PDDL."""

    objects: tuple[ObjectDecl, ...] = ()
    init: tuple[Fact, ...] = ()
    goal: tuple[Fact, ...] = ()
    extra_keys: tuple[str, ...] = field(default=(), compare=False)
    """Top-level keys the input had beyond objects/init/goal (reported by Level 1)."""

    def to_json(self) -> dict[str, Any]:
        return {
            "objects": [o.to_json() for o in self.objects],
            "init": [f.to_json() for f in self.init],
            "goal": [f.to_json() for f in self.goal],
        }

    def goal_holds_initially(self) -> bool:
        """Tell whether every goal literal already holds in the initial state (closed world):
        the empty plan would reach the goal."""
        init = {fact.atom() for fact in self.init}
        return all((fact.atom() in init) != fact.negated for fact in self.goal)

    @classmethod
    def from_json(cls, data: Any) -> Extraction:
        """Read the extraction JSON. Raises ``ExtractionFormatError`` when it is not shaped so.

        Unknown keys inside objects and facts are kept out here and reported by Level 1 via
        ``app.planning.check``, which reads the raw JSON itself.
        """
        if not isinstance(data, Mapping):
            raise ExtractionFormatError("the extraction must be a JSON object")
        extra = tuple(sorted(str(k) for k in data if k not in {"objects", "init", "goal"}))
        return cls(
            objects=tuple(_object(o, i) for i, o in enumerate(_list(data, "objects"))),
            init=tuple(_fact(f, "init", i) for i, f in enumerate(_list(data, "init"))),
            goal=tuple(_fact(f, "goal", i) for i, f in enumerate(_list(data, "goal"))),
            extra_keys=extra,
        )

    @classmethod
    def from_problem(cls, problem: ProblemModel) -> Extraction:
        """Turn a parsed problem into an extraction (the oracle, and round-trip tests).

        Raises ``ExtractionFormatError`` when the goal is not a conjunction of literals.
        """
        if problem.goal is None:
            raise ExtractionFormatError(
                "the problem's goal uses connectives beyond a conjunction of literals"
            )
        return cls(
            objects=tuple(ObjectDecl(n, t) for n, t in problem.objects.items()),
            init=tuple(Fact(a.predicate, a.args) for a in problem.init),
            goal=tuple(_literal_fact(lit) for lit in problem.goal),
        )

    def merged(self, other: Extraction) -> Extraction:
        """Return this extraction with ``other``'s objects and facts appended."""
        return Extraction(
            objects=self.objects + other.objects,
            init=self.init + other.init,
            goal=self.goal + other.goal,
            extra_keys=self.extra_keys + other.extra_keys,
        )


def _literal_fact(lit: Literal) -> Fact:
    return Fact(lit.atom.predicate, lit.atom.args, lit.negated)


def _list(data: Mapping[str, Any], key: str) -> Iterable[Any]:
    value = data.get(key, [])
    if value is None:
        return []
    if not isinstance(value, list):
        raise ExtractionFormatError(f"'{key}' must be a list, got {type(value).__name__}")
    return value


def _text(value: Any) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, bool) or value is None:
        raise ExtractionFormatError(f"expected a name, got {value!r}")
    if isinstance(value, int | float):
        return str(value)
    raise ExtractionFormatError(f"expected a name, got {type(value).__name__}")


def _object(item: Any, index: int) -> ObjectDecl:
    if isinstance(item, str):
        return ObjectDecl(item, None)
    if not isinstance(item, Mapping) or "name" not in item:
        raise ExtractionFormatError(f"objects[{index}] must be an object with a 'name'")
    type_ = item.get("type")
    return ObjectDecl(_text(item["name"]), None if type_ in (None, "") else _text(type_))


def _fact(item: Any, section: str, index: int) -> Fact:
    if not isinstance(item, Mapping) or "predicate" not in item:
        raise ExtractionFormatError(f"{section}[{index}] must be an object with a 'predicate'")
    args = item.get("args", [])
    if args is None:
        args = []
    if not isinstance(args, list):
        raise ExtractionFormatError(f"{section}[{index}].args must be a list")
    negated = item.get("negated", False)
    if not isinstance(negated, bool):
        raise ExtractionFormatError(f"{section}[{index}].negated must be true or false")
    return Fact(_text(item["predicate"]), tuple(_text(a) for a in args), negated)
