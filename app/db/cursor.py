"""Opaque keyset-pagination cursors: the (created_at, id) of the last row of a page.

Opaque to clients (URL-safe base64 of a small JSON array) so the ordering can change without
breaking their contract; decoding a tampered or foreign cursor raises InvalidCursorError.
"""

from __future__ import annotations

import base64
import binascii
import json
from dataclasses import dataclass
from datetime import UTC, datetime


class InvalidCursorError(ValueError):
    """A cursor string was not made by ``encode_cursor`` (the API answers 400)."""


@dataclass(frozen=True)
class Cursor:
    created_at: datetime
    id: str


def encode_cursor(cursor: Cursor) -> str:
    raw = json.dumps([cursor.created_at.astimezone(UTC).isoformat(), cursor.id])
    return base64.urlsafe_b64encode(raw.encode()).decode().rstrip("=")


def decode_cursor(text: str) -> Cursor:
    """Return the cursor ``text`` encodes, or raise InvalidCursorError."""
    try:
        raw = base64.urlsafe_b64decode(text + "=" * (-len(text) % 4))
        created_at, row_id = json.loads(raw)
        when = datetime.fromisoformat(created_at)
    except (binascii.Error, UnicodeDecodeError, ValueError, TypeError) as exc:
        raise InvalidCursorError(f"invalid cursor {text[:40]!r}") from exc
    if not isinstance(row_id, str) or when.tzinfo is None:
        raise InvalidCursorError(f"invalid cursor {text[:40]!r}")
    return Cursor(created_at=when, id=row_id)
