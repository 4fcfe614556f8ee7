"""Which plan format a ``GET /v1/jobs/{id}/plan`` answers with, and its Content-Type.

A client names a format with ``?format=`` or asks for one with an ``Accept`` header; the name
wins. Media types are HTTP's, so they live here; the core (``app.planning.export``) only writes
each ``PlanFormat``.
"""

from __future__ import annotations

from types import MappingProxyType

from app.api.errors import NotAcceptable
from app.planning.export import DEFAULT_FORMAT, PlanFormat

# The first is what the format is served as unless the client asked for another of these.
_MEDIA_TYPES = MappingProxyType({
    PlanFormat.JSON: ("application/json",),
    PlanFormat.PDDL: ("text/plain", "application/x-pddl-plan", "text/x-pddl"),
    PlanFormat.BT: ("application/xml", "text/xml"),
})
# A wildcard range takes the first format under it (``*/*`` the default).
_RANGES = {"*/*": DEFAULT_FORMAT, "application/*": PlanFormat.JSON, "text/*": PlanFormat.PDDL}


def media_types(fmt: PlanFormat) -> tuple[str, ...]:
    """The media types the format is served as, its own first."""
    return _MEDIA_TYPES[fmt]


def content_type(fmt: PlanFormat, media_type: str | None = None) -> str:
    """The Content-Type to serve the format with: ``media_type`` when it is one of the format's
    (what the client asked for), else its own; text is UTF-8."""
    own = _MEDIA_TYPES[fmt]
    chosen = media_type if media_type in own else own[0]
    return chosen if fmt is PlanFormat.JSON else f"{chosen}; charset=utf-8"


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
    return next((f for f, types in _MEDIA_TYPES.items() if media in types), None)


def negotiate(named: PlanFormat | None, accept: str | None) -> tuple[PlanFormat, str]:
    """Return the format to answer with and its Content-Type: ``named`` when given (it wins over
    ``Accept``), else the best-quality range of ``Accept`` that names a format, else the default.
    Raises ``NotAcceptable`` for an ``Accept`` that names no format (and no wildcard)."""
    if named is not None:
        return named, content_type(named)
    if accept is None or not accept.strip():
        return DEFAULT_FORMAT, content_type(DEFAULT_FORMAT)
    for media in _ranges(accept):
        found = _by_media_type(media)
        if found is not None:
            return found, content_type(found, media)
    offered = ", ".join(m for types in _MEDIA_TYPES.values() for m in types)
    raise NotAcceptable(f"no plan format is served as {accept!r}; offered: {offered} "
                        "(or name one with ?format=)")
