"""What every ``duplex`` command shares: its error, reading inputs, the domain library."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from app.config import Settings
from app.planning import (
    DomainLibrary,
    DomainSpec,
    load_library,
)
from app.planning.export.formats import PlanFormat

if TYPE_CHECKING:
    pass

EXIT_OK, EXIT_NOT_FOUND, EXIT_USAGE = 0, 1, 2
PLAN_FORMATS = [f.value for f in PlanFormat]


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


def read_input(path: str, what: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CLIError(f"cannot read {what} '{path}': {exc}") from exc


def open_library(settings: Settings, *, validate: bool = False) -> DomainLibrary:
    return load_library(settings.domains_dir, validate=validate)


def domain_arg(settings: Settings, value: str) -> tuple[DomainSpec | None, str | None]:
    """A DOMAIN argument is a built-in id (or alias) or a PDDL file."""
    path = Path(value)
    if path.is_file():
        return None, read_input(value, "domain")
    spec = open_library(settings).get(value)
    if spec is None:
        raise CLIError(f"'{value}' is neither a domain file nor a known domain id")
    return spec, None


def emit(as_json: bool, data: dict[str, Any], text: str) -> None:
    print(json.dumps(data, indent=2) if as_json else text)
