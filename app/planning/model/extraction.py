"""The extraction: objects, initial facts and goal facts, as the LLM returns them.

See the contract in DESIGN.md. ``Extraction.from_json`` only checks the coarse shape (an object
with lists of objects); everything finer is the Level-1 checker's job, which records each fix.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from app.planning.model.errors import ExtractionFormatError, GoalNotConjunctiveError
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
class Number:
    """The initial value of a numeric function (``(= (road-length l1 l2) 5)``)."""

    function: str
    args: tuple[str, ...] = ()
    value: float = 0.0

    def to_json(self) -> dict[str, Any]:
        # A whole number is written as one: the planner reads costs as integers.
        value: float | int = int(self.value) if self.value.is_integer() else self.value
        return {"function": self.function, "args": list(self.args), "value": value}

    @property
    def value_text(self) -> str:
        """The value as PDDL writes it: 5, not 5.0."""
        return str(int(self.value)) if self.value.is_integer() else str(self.value)

    def __str__(self) -> str:
        return "(= (" + " ".join((self.function, *self.args)) + f") {self.value_text})"


SECTIONS = frozenset({"objects", "init", "goal", "numbers"})
"""The top-level keys of the extraction JSON (``numbers`` only where the domain has functions)."""


@dataclass(frozen=True)
class Extraction:
    """What an extractor read from a task: its objects, initial facts and goal facts, in the
    extraction JSON's shape (``from_json``/``to_json``); Level 1 checks it, the mapper turns it
    into problem PDDL."""

    objects: tuple[ObjectDecl, ...] = ()
    init: tuple[Fact, ...] = ()
    goal: tuple[Fact, ...] = ()
    extra_keys: tuple[str, ...] = field(default=(), compare=False)
    """Top-level keys the input had beyond objects/init/goal/numbers (reported by Level 1)."""
    numbers: tuple[Number, ...] = ()
    """Initial values of the domain's numeric functions (action costs)."""

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "objects": [o.to_json() for o in self.objects],
            "init": [f.to_json() for f in self.init],
            "goal": [f.to_json() for f in self.goal],
        }
        if self.numbers:  # the JSON of a domain without functions stays as it was
            data["numbers"] = [n.to_json() for n in self.numbers]
        return data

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
        extra = tuple(sorted(str(k) for k in data if k not in SECTIONS))
        return cls(
            objects=tuple(_object(o, i) for i, o in enumerate(_list(data, "objects"))),
            init=tuple(_fact(f, "init", i) for i, f in enumerate(_list(data, "init"))),
            goal=tuple(_fact(f, "goal", i) for i, f in enumerate(_list(data, "goal"))),
            extra_keys=extra,
            numbers=tuple(_number(n, i) for i, n in enumerate(_list(data, "numbers"))),
        )

    @classmethod
    def from_problem(cls, problem: ProblemModel) -> Extraction:
        """Turn a parsed problem into an extraction (the oracle, and round-trip tests).

        Raises ``GoalNotConjunctiveError`` when the goal is not a conjunction of literals.
        """
        if problem.goal is None:
            used = problem.goal_connectives
            raise GoalNotConjunctiveError(
                "the problem's goal uses " + (", ".join(f"'{c}'" for c in used) or "connectives")
                + " beyond a conjunction of literals, which an extraction cannot state (it "
                "lists goal facts, each true or negated)", used)
        return cls(
            objects=tuple(ObjectDecl(n, t) for n, t in problem.objects.items()),
            init=tuple(Fact(a.predicate, a.args) for a in problem.init),
            goal=tuple(_literal_fact(lit) for lit in problem.goal),
            numbers=tuple(Number(atom.predicate, atom.args, value)
                          for atom, value in problem.numbers),
        )

    def merged(self, other: Extraction) -> Extraction:
        """Return this extraction with ``other``'s objects and facts appended."""
        return Extraction(
            objects=self.objects + other.objects,
            init=self.init + other.init,
            goal=self.goal + other.goal,
            extra_keys=self.extra_keys + other.extra_keys,
            numbers=self.numbers + other.numbers,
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


def _number(item: Any, index: int) -> Number:
    if not isinstance(item, Mapping) or "function" not in item:
        raise ExtractionFormatError(f"numbers[{index}] must be an object with a 'function'")
    args = item.get("args") or []
    if not isinstance(args, list):
        raise ExtractionFormatError(f"numbers[{index}].args must be a list")
    value = item.get("value")
    if isinstance(value, str):
        try:
            value = float(value.strip())
        except ValueError:
            value = None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ExtractionFormatError(f"numbers[{index}].value must be a number, got {value!r}")
    return Number(_text(item["function"]), tuple(_text(a) for a in args), float(value))
