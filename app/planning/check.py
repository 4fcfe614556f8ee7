"""Level-1 checks: deterministic validation and normalisation of an extraction (no LLM).

Every fix is recorded as a diagnostic (code, message, subject). Fixes are applied only where the
result is unambiguous; what cannot be fixed is reported with severity ``error`` and left for the
slow system. The output extraction only ever holds PDDL-safe names, declared predicates with the
right arity, and objects with declared types, so the mapper can always write valid PDDL.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.errors import ExtractionFormatError
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.names import SafeNamer, normalise, squash
from app.planning.model.pddl import ArgTypes, DomainModel

MAX_OBJECTS = 500
MAX_FACTS = 5000

_OBJECT_KEYS = {"name", "type"}

# A name holding list separators, quotes, brackets or inner spaces is several names glued
# together or a fragment of broken JSON ("b1, b2, b3", "type':'room'}"): never a name to keep.
_GLUED = re.compile(r"[,;:'\"`{}\[\]()<>#|\\]|\S\s+\S")
_SHOWN_CHARS = 80


def glued(name: str) -> bool:
    """Tell whether ``name`` is several names or a JSON fragment rather than one name."""
    return bool(_GLUED.search(name))


def _shown(raw: str) -> str:
    return repr(raw if len(raw) <= _SHOWN_CHARS else raw[:_SHOWN_CHARS] + "…")
_FACT_KEYS = {"predicate", "args", "negated"}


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


def _d(code: str, message: str, severity: Severity, *subject: str) -> Diagnostic:
    return Diagnostic(level=1, code=code, message=message, severity=severity, subject=subject)


class _Vocabulary:
    """Resolves names of predicates and types, tolerating case and separator differences."""

    def __init__(self, names: Iterable[str]) -> None:
        self.exact = set(names)
        by_squash: dict[str, set[str]] = {}
        for name in self.exact:
            by_squash.setdefault(squash(name), set()).add(name)
        self.by_squash = by_squash

    def resolve(self, name: str) -> tuple[str | None, bool]:
        """Return (declared name or None, whether it needed more than case/space normalising)."""
        key = normalise(name)
        if key in self.exact:
            return key, False
        candidates = self.by_squash.get(squash(name), set())
        if len(candidates) == 1:
            return next(iter(candidates)), True
        return None, False


def _unknown_keys(data: Any) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    if not isinstance(data, Mapping):
        return found
    for key in sorted(str(k) for k in data if k not in {"objects", "init", "goal"}):
        found.append(_d("unknown_key", f"ignored unknown top-level key '{key}'", Severity.INFO, key))
    sections = (("objects", _OBJECT_KEYS), ("init", _FACT_KEYS), ("goal", _FACT_KEYS))
    for section, allowed in sections:
        items = data.get(section)
        if not isinstance(items, list):
            continue
        for i, item in enumerate(items):
            # The set difference is the common case's whole cost: no unknown keys at all.
            if isinstance(item, Mapping) and (unknown := item.keys() - allowed):
                for key in sorted(str(k) for k in unknown):
                    found.append(
                        _d("unknown_key", f"ignored unknown key '{key}' in {section}[{i}]",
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
    if len(extraction.init) + len(extraction.goal) > MAX_FACTS:
        raise ExtractionFormatError(f"the extraction has more than {MAX_FACTS} facts")
    return _Checker(model, diagnostics).run(extraction)


class _Checker:
    def __init__(self, model: DomainModel, diagnostics: list[Diagnostic]) -> None:
        self.model = model
        self.diagnostics = diagnostics
        self.predicates = _Vocabulary(model.predicates)
        self.types = _Vocabulary(model.types)
        self.constants = set(model.constants)
        self.namer = SafeNamer(reserved=set(self.constants))
        self.inferred: dict[str, list[str]] = {}
        # A name is reported once, not once per fact that uses it: an extraction with thousands
        # of facts about one badly named object would otherwise bury every other diagnostic.
        self._reported_names: set[str] = set()
        self.dropped: dict[str, int] = {}
        """Facts dropped as unfixable, by section (duplicates are not counted)."""

    def note(self, code: str, message: str, severity: Severity, *subject: str) -> None:
        self.diagnostics.append(_d(code, message, severity, *subject))

    def _drop(self, section: str) -> None:
        self.dropped[section] = self.dropped.get(section, 0) + 1

    def _note_inferred(self) -> None:
        # One diagnostic per type, not per object: a scene graph can leave hundreds untyped.
        for type_, names in sorted(self.inferred.items()):
            shown = ", ".join(f"'{n}'" for n in names[:10])
            more = f" and {len(names) - 10} more" if len(names) > 10 else ""
            self.note("type_inferred",
                      f"{shown}{more} typed '{type_}' from the facts that use them",
                      Severity.INFO, *names)

    def run(self, extraction: Extraction) -> CheckResult:
        every_name = [o.name for o in extraction.objects] + [
            a for f in (*extraction.init, *extraction.goal) for a in f.args
        ]
        self.namer.reserve(every_name)
        init = self._facts(extraction.init, "init")
        goal = self._facts(extraction.goal, "goal")
        objects = self._objects(extraction.objects, init + goal)
        self._note_inferred()
        init, goal = self._check_args(objects, init, "init"), self._check_args(objects, goal, "goal")
        dropped = self.dropped.get("goal", 0)
        if dropped and goal:
            # What is left is a smaller task, not the one asked for: no repair may plan it as is.
            self.note("goal_facts_dropped",
                      f"{dropped} goal fact(s) could not be kept (see above); the goal left is "
                      "not the goal extracted", Severity.ERROR)
        self._check_goal(init, goal)
        renamed = {k: v for k, v in self.namer.mapping.items() if k != v}
        ordered = tuple(ObjectDecl(n, t) for n, t in objects.items())
        return CheckResult(
            Extraction(objects=ordered, init=tuple(init), goal=tuple(goal)),
            tuple(self.diagnostics),
            renamed,
        )

    # -- names -----------------------------------------------------------------------------
    def _object_name(self, raw: str) -> str:
        key = normalise(raw)
        if key in self.constants:
            return key
        safe = self.namer.name(raw)
        if raw in self._reported_names:
            return safe
        self._reported_names.add(raw)
        if raw != safe and key == safe:
            self.note("name_normalised", f"'{raw}' read as '{safe}'", Severity.INFO, safe)
        elif key != safe:
            self.note(
                "name_rewritten",
                f"'{raw}' is not a safe PDDL name; rewritten to '{safe}'",
                Severity.WARNING, safe,
            )
        return safe

    # -- facts -----------------------------------------------------------------------------
    def _facts(self, facts: Iterable[Fact], section: str) -> list[Fact]:
        seen: set[Fact] = set()
        result: list[Fact] = []
        for fact in facts:
            name, fuzzy = self.predicates.resolve(fact.predicate)
            if name is None:
                self.note(
                    "unknown_predicate",
                    f"{section}: '{fact.predicate}' is not a predicate of this domain; fact dropped",
                    Severity.ERROR, str(fact),
                )
                self._drop(section)
                continue
            if fuzzy:
                self.note(
                    "predicate_normalised", f"'{fact.predicate}' read as predicate '{name}'",
                    Severity.INFO, name,
                )
            if bad := next((a for a in fact.args if glued(a)), None):
                self.note(
                    "glued_argument",
                    f"{section}: {name} has the argument {_shown(bad)}, which is not one object "
                    "name (separators, quotes, brackets or spaces inside); fact dropped: give "
                    "each object its own argument", Severity.ERROR, bad[:_SHOWN_CHARS],
                )
                self._drop(section)
                continue
            args = tuple(self._object_name(a) for a in fact.args)
            arity = self.model.predicates[name].arity
            if len(args) != arity:
                self.note(
                    "wrong_arity",
                    f"{section}: '{name}' takes {arity} argument(s), got {len(args)}; fact dropped",
                    Severity.ERROR, str(Fact(name, args, fact.negated)),
                )
                self._drop(section)
                continue
            fixed = Fact(name, args, fact.negated)
            if section == "init" and fixed.negated:
                self.note(
                    "negated_init",
                    f"init: {fixed} dropped: the initial state lists only true facts "
                    "(closed world)", Severity.WARNING, str(fixed),
                )
                continue
            if fixed in seen:
                self.note("duplicate_fact", f"{section}: {fixed} listed twice", Severity.INFO,
                          str(fixed))
                continue
            seen.add(fixed)
            result.append(fixed)
        return result

    # -- objects and types -----------------------------------------------------------------
    def _positions(self, facts: Iterable[Fact]) -> dict[str, list[ArgTypes]]:
        positions: dict[str, list[ArgTypes]] = {}
        for fact in facts:
            sig = self.model.predicates[fact.predicate]
            for arg, allowed in zip(fact.args, sig.arg_types, strict=True):
                positions.setdefault(arg, []).append(allowed)
        return positions

    def _infer_type(self, uses: list[ArgTypes]) -> str | None:
        candidates = [
            t for t in self.model.types if all(self.model.is_subtype(t, allowed) for allowed in uses)
        ]
        if not candidates:
            return None
        # The most general candidate that still fits every use: a subtype would be a guess.
        general = [
            c for c in candidates
            if not any(o != c and o in self.model.ancestors(c) for o in candidates)
        ]
        return general[0] if len(general) == 1 else None

    def _resolve_type(self, raw: str, name: str, uses: list[ArgTypes]) -> str | None:
        resolved, fuzzy = self.types.resolve(raw)
        if resolved is not None:
            if fuzzy:
                self.note("type_normalised", f"type '{raw}' read as '{resolved}'", Severity.INFO,
                          name)
            return resolved
        inferred = self._infer_type(uses) if uses else None
        if inferred is not None:
            self.note(
                "unknown_type_inferred",
                f"'{raw}' is not a type of this domain; '{name}' typed '{inferred}' from the facts "
                "that use it", Severity.WARNING, name,
            )
            return inferred
        self.note("unknown_type", f"'{raw}' is not a type of this domain (object '{name}')",
                  Severity.ERROR, name)
        return None

    def _objects(self, declared: Iterable[ObjectDecl], facts: list[Fact]) -> dict[str, str]:
        uses = self._positions(facts)
        objects: dict[str, str] = {}
        for decl in declared:
            if glued(decl.name):
                self.note(
                    "glued_object_name",
                    f"the object name {_shown(decl.name)} is not one name (separators, quotes, "
                    "brackets or spaces inside); declaration dropped", Severity.ERROR,
                    decl.name[:_SHOWN_CHARS],
                )
                continue
            name = self._object_name(decl.name)
            if name in self.constants:
                self.note(
                    "constant_redeclared",
                    f"'{name}' is a constant of the domain and must not be declared as an object; "
                    "declaration dropped", Severity.INFO, name,
                )
                continue
            type_ = (
                self._resolve_type(decl.type, name, uses.get(name, []))
                if decl.type is not None else None
            )
            if type_ is None and decl.type is None:
                type_ = self._infer_type(uses.get(name, []))
                if type_ is None:
                    self.note(
                        "type_missing",
                        f"object '{name}' has no type and none can be inferred from its facts",
                        Severity.ERROR, name,
                    )
                    continue
                self.inferred.setdefault(type_, []).append(name)
            if type_ is None:
                continue
            if name in objects and objects[name] != type_:
                kept = self._more_specific(objects[name], type_)
                if kept is None:
                    self.note(
                        "conflicting_types",
                        f"'{name}' declared both '{objects[name]}' and '{type_}'",
                        Severity.ERROR, name,
                    )
                    continue
                objects[name] = kept
                self.note("duplicate_object", f"'{name}' declared twice; kept type '{kept}'",
                          Severity.INFO, name)
                continue
            if name in objects:
                self.note("duplicate_object", f"'{name}' declared twice", Severity.INFO, name)
                continue
            objects[name] = type_
        for name in sorted(set(uses) - set(objects) - self.constants):
            # Never declared on the extractor's behalf: a name only facts use is as likely a
            # misspelling or an invention as a forgotten declaration.
            inferred = self._infer_type(uses[name])
            hint = f" (its facts fit type '{inferred}')" if inferred is not None else ""
            self.note(
                "undeclared_object",
                f"'{name}' is used in facts but not declared as an object{hint}; declare it "
                "in 'objects' if the task names it", Severity.ERROR, name,
            )
        return objects

    def _more_specific(self, a: str, b: str) -> str | None:
        if a in self.model.ancestors(b):
            return b
        if b in self.model.ancestors(a):
            return a
        return None

    def _check_args(self, objects: Mapping[str, str], facts: list[Fact], section: str) -> list[Fact]:
        kept: list[Fact] = []
        for fact in facts:
            sig = self.model.predicates[fact.predicate]
            bad = None
            for arg, allowed in zip(fact.args, sig.arg_types, strict=True):
                type_ = self.model.constants.get(arg) or objects.get(arg)
                if type_ is None:
                    bad = f"'{arg}' is not a declared object"
                elif not self.model.is_subtype(type_, allowed):
                    bad = f"'{arg}' is a {type_}, but '{fact.predicate}' expects {' or '.join(allowed)}"
                if bad:
                    break
            if bad:
                self.note("argument_type_mismatch", f"{section}: {fact} dropped: {bad}",
                          Severity.ERROR, str(fact))
                self._drop(section)
                continue
            kept.append(fact)
        return kept

    def _check_goal(self, init: list[Fact], goal: list[Fact]) -> None:
        if not goal:
            self.note("empty_goal", "the extraction has no goal facts", Severity.ERROR)
            return
        positive = {f.atom() for f in goal if not f.negated}
        for fact in goal:
            if fact.negated and fact.atom() in positive:
                self.note("contradictory_goal", f"the goal asks for {fact.atom()} and its negation",
                          Severity.ERROR, str(fact.atom()))
