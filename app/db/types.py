"""Portable column types: UTC timestamps and string-valued enums that read back as enums.

SQLite has no time-zone-aware timestamp: SQLAlchemy stores a ``DateTime(timezone=True)`` there as
a naive ISO string and reads it back naive. ``UTCDateTime`` makes both backends behave the same:
an aware datetime goes in (a naive one is refused, because its zone is a guess), it is stored as
UTC, and an aware UTC datetime comes out. On SQLite every value has the same fixed-width UTC
format, so comparisons and ORDER BY on the text column agree with time order (keyset pagination
and lease expiry rely on that).
"""

from __future__ import annotations

from datetime import UTC, datetime
from enum import StrEnum
from typing import Any, TypeVar

from sqlalchemy import DateTime, Dialect, String
from sqlalchemy.types import TypeDecorator

E = TypeVar("E", bound=StrEnum)


def utcnow() -> datetime:
    """Return the current time, aware, in UTC (the only clock the storage layer uses)."""
    return datetime.now(UTC)


class UTCDateTime(TypeDecorator[datetime]):
    """``DateTime(timezone=True)`` that always binds and returns aware UTC datetimes."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None or value.utcoffset() is None:
            raise ValueError(f"naive datetime {value!r} refused: pass an aware (UTC) datetime")
        as_utc = value.astimezone(UTC)
        # SQLite's DateTime ignores tzinfo when formatting; strip it so the stored text is
        # plainly UTC and never depends on the driver's handling of offsets.
        return as_utc.replace(tzinfo=None) if dialect.name == "sqlite" else as_utc

    def process_result_value(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None:
            return value.replace(tzinfo=UTC)
        return value.astimezone(UTC)


class StrEnumType(TypeDecorator[E]):
    """A ``VARCHAR`` holding a ``StrEnum``'s value; reads back as the enum member.

    Not SQLAlchemy's ``Enum``: that creates a native type on PostgreSQL whose values need a
    migration of their own to extend. A plain string column plus a CHECK constraint (declared
    on the table) keeps both backends alike and the migrations simple.
    """

    impl = String
    cache_ok = True

    def __init__(self, enum_cls: type[E], length: int = 16) -> None:
        super().__init__(length)
        self.enum_cls = enum_cls
        self.length = length

    def process_bind_param(self, value: E | str | None, dialect: Dialect) -> str | None:
        if value is None:
            return None
        return self.enum_cls(value).value

    def process_result_value(self, value: Any, dialect: Dialect) -> E | None:
        if value is None:
            return None
        return self.enum_cls(value)
