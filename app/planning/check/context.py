"""What every Level-1 check shares: the domain's names, the safe-name map, the diagnostics so far."""

from __future__ import annotations

import re
from collections.abc import Iterable

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.names import SafeNamer, normalise, squash
from app.planning.model.pddl import DomainModel

# A name holding list separators, quotes, brackets or inner spaces is several names glued
# together or a fragment of broken JSON ("b1, b2, b3", "type':'room'}"): never a name to keep.
_GLUED = re.compile(r"[,;:'\"`{}\[\]()<>#|\\]|\S\s+\S")
SHOWN_CHARS = 80


def glued(name: str) -> bool:
    """Tell whether ``name`` is several names or a JSON fragment rather than one name."""
    return bool(_GLUED.search(name))


def excerpt(raw: str) -> str:
    """``raw`` quoted for a message, cut to ``SHOWN_CHARS``."""
    return repr(raw if len(raw) <= SHOWN_CHARS else raw[:SHOWN_CHARS] + "…")


def diagnostic(code: str, message: str, severity: Severity, *subject: str) -> Diagnostic:
    return Diagnostic(level=1, code=code, message=message, severity=severity, subject=subject)


class NameResolver:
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


class CheckContext:
    """One extraction's check in progress."""

    def __init__(self, model: DomainModel, diagnostics: list[Diagnostic]) -> None:
        self.model = model
        self.diagnostics = diagnostics
        self.predicates = NameResolver(model.predicates)
        self.types = NameResolver(model.types)
        self.constants = set(model.constants)
        self.namer = SafeNamer(reserved=set(self.constants))
        self.inferred: dict[str, list[str]] = {}
        # A name is reported once, not once per fact that uses it: an extraction with thousands
        # of facts about one badly named object would otherwise bury every other diagnostic.
        self._reported_names: set[str] = set()
        self.dropped: dict[str, int] = {}
        """Facts dropped as unfixable, by section (duplicates are not counted)."""

    def note(self, code: str, message: str, severity: Severity, *subject: str) -> None:
        self.diagnostics.append(diagnostic(code, message, severity, *subject))

    def drop(self, section: str) -> None:
        self.dropped[section] = self.dropped.get(section, 0) + 1

    def object_name(self, raw: str) -> str:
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
