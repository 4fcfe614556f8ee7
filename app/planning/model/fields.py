"""Readers for the name and list fields of ``domain.yaml`` sections, with the error to raise."""

from __future__ import annotations

from typing import Any

from app.planning.model.errors import PlanningError


def text_field(value: Any, where: str, error: type[PlanningError], what: str = "string") -> str:
    """A non-empty string, stripped; raise ``error`` naming ``where`` otherwise."""
    if not isinstance(value, str) or not value.strip():
        raise error(f"{where} must be a non-empty {what}")
    return value.strip()


def text_list(value: Any, where: str, error: type[PlanningError], what: str = "string"
              ) -> tuple[str, ...]:
    """None (empty), one string, or a list of non-empty strings."""
    if value is None:
        return ()
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list):
        raise error(f"{where} must be a {what} or a list of {what}s")
    return tuple(text_field(v, f"{where}[{i}]", error, what) for i, v in enumerate(value))
