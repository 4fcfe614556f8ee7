"""The export formats by name and by media type, in one place for the API, the CLI and the client.

``PlanFormat.JSON`` (the structured plan, ``to_json``), ``PDDL`` (an IPC plan file) and ``BT``
(BehaviorTree.CPP v4 XML). A client names one with ``?format=`` (or ``--format``) or asks for it
with an ``Accept`` header; ``negotiate`` applies both, the explicit name first.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from app.planning.export.behavior_tree import to_behavior_tree
from app.planning.export.json_plan import to_json
from app.planning.export.pddl_plan import to_pddl_plan
from app.planning.export.structured import StructuredPlan
from app.planning.model.errors import PlanningError


class PlanFormat(StrEnum):
    JSON = "json"
    PDDL = "pddl"
    BT = "bt"


DEFAULT_FORMAT = PlanFormat.JSON


class UnknownPlanFormatError(PlanningError):
    """A format name that is not one of ``PlanFormat``."""

    code = "unknown_plan_format"


class NotAcceptableError(PlanningError):
    """An ``Accept`` header that names none of the formats' media types."""

    code = "not_acceptable"


@dataclass(frozen=True)
class _Kind:
    media_types: tuple[str, ...]
    """The first is what the format is served as unless the client asked for another of these."""
    write: Callable[[StructuredPlan, bool], dict[str, Any] | str]


_KINDS: dict[PlanFormat, _Kind] = {
    PlanFormat.JSON: _Kind(("application/json",), lambda plan, _checks: to_json(plan)),
    PlanFormat.PDDL: _Kind(("text/plain", "application/x-pddl-plan", "text/x-pddl"),
                           lambda plan, _checks: to_pddl_plan(plan)),
    PlanFormat.BT: _Kind(("application/xml", "text/xml"),
                         lambda plan, checks: to_behavior_tree(plan, checks=checks)),
}
# A wildcard range takes the first format under it (``*/*`` the default).
_RANGES = {"*/*": DEFAULT_FORMAT, "application/*": PlanFormat.JSON, "text/*": PlanFormat.PDDL}


def media_types(fmt: PlanFormat) -> tuple[str, ...]:
    """The media types the format is served as, its own first."""
    return _KINDS[fmt].media_types


def content_type(fmt: PlanFormat, media_type: str | None = None) -> str:
    """The Content-Type to serve the format with: ``media_type`` when it is one of the format's
    (what the client asked for), else its own; text is UTF-8."""
    chosen = media_type if media_type in _KINDS[fmt].media_types else _KINDS[fmt].media_types[0]
    return chosen if fmt is PlanFormat.JSON else f"{chosen}; charset=utf-8"


def parse_format(name: str) -> PlanFormat:
    """Return the format of that name (any case); ``UnknownPlanFormatError`` names the known ones."""
    try:
        return PlanFormat(name.strip().lower())
    except ValueError:
        known = ", ".join(f.value for f in PlanFormat)
        raise UnknownPlanFormatError(f"unknown plan format {name!r}; known: {known}") from None


def _ranges(accept: str) -> list[str]:
    """The header's media ranges, best quality first, ties in their order (RFC 9110 12.5.1);
    those of quality 0 (refused) left out."""
    ranges: list[tuple[float, int, str]] = []
    for position, part in enumerate(accept.split(",")):
        media, *params = (p.strip() for p in part.split(";"))
        quality = 1.0
        for param in params:
            key, _, value = param.partition("=")
            if key.strip().lower() == "q":
                try:
                    quality = float(value)
                except ValueError:
                    quality = 0.0
        if media and quality > 0:
            ranges.append((-quality, position, media.lower()))
    return [media for _quality, _position, media in sorted(ranges)]


def _by_media_type(media: str) -> PlanFormat | None:
    if media in _RANGES:
        return _RANGES[media]
    return next((f for f, kind in _KINDS.items() if media in kind.media_types), None)


def negotiate(name: str | None, accept: str | None) -> tuple[PlanFormat, str]:
    """Return the format to answer with and its Content-Type: ``name`` when given (it wins over
    ``Accept``), else the best-quality range of ``Accept`` that names a format, else the default.

    Raises ``UnknownPlanFormatError`` for an unknown name, ``NotAcceptableError`` for an
    ``Accept`` that names no format (and no wildcard)."""
    if name is not None:
        fmt = parse_format(name)
        return fmt, content_type(fmt)
    if accept is None or not accept.strip():
        return DEFAULT_FORMAT, content_type(DEFAULT_FORMAT)
    for media in _ranges(accept):
        found = _by_media_type(media)
        if found is not None:
            return found, content_type(found, media)
    offered = ", ".join(m for kind in _KINDS.values() for m in kind.media_types)
    raise NotAcceptableError(f"no plan format is served as {accept!r}; offered: {offered} "
                             "(or name one with ?format=)")


def export(plan: StructuredPlan, fmt: PlanFormat, *, checks: bool = False) -> dict[str, Any] | str:
    """Return the plan in the format: JSON data for ``json``, text for ``pddl`` and ``bt``.
    ``checks`` adds the precondition ``Condition`` nodes to ``bt`` (the others ignore it)."""
    return _KINDS[fmt].write(plan, checks)
