"""Where the Fast Downward of the ``up-fast-downward`` wheel lives, and which version it is."""

from __future__ import annotations

import functools
import importlib.util
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from app.planning.model.errors import PlannerUnavailableError

_VERSION_LINE = re.compile(r"""__version__\s*=\s*["']([^"']+)["']""")


@dataclass(frozen=True)
class PlannerPaths:
    python: str
    """The interpreter that runs the translator."""
    translator_root: Path
    """The ``sys.path`` entry that holds the ``fast_downward.translate`` package."""
    search_binary: Path
    driver_script: Path
    """``fast-downward.py``: never run by the service (the overhead benchmark runs it); its
    folder holds the ``driver/version.py`` that ``planner_version`` reads."""


@functools.cache
def planner_paths() -> PlannerPaths:
    """Locate the wheel's search binary and translator; raise PlannerUnavailableError if absent."""
    # find_spec on a top-level name does not import it (its __init__ needs unified_planning).
    spec = importlib.util.find_spec("up_fast_downward")
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    if not locations:
        raise PlannerUnavailableError(
            "Fast Downward is not installed: the 'up-fast-downward' package is missing"
        )
    root = Path(locations[0]) / "downward"
    binary = root / "builds" / "release" / "bin" / "downward"
    if not (binary.is_file() and os.access(binary, os.X_OK)):
        raise PlannerUnavailableError(f"Fast Downward search binary missing: {binary}")
    return PlannerPaths(
        python=sys.executable,
        translator_root=_translator_root(binary.parent),
        search_binary=binary,
        driver_script=root / "fast-downward.py",
    )


def _translator_root(bin_dir: Path) -> Path:
    # Prefer the translator built with the binary (the one the driver runs): its output format
    # is the one the binary reads. The separate PyPI package is the fallback.
    if (bin_dir / "fast_downward" / "translate" / "__main__.py").is_file():
        return bin_dir
    spec = importlib.util.find_spec("fast_downward.translate")
    if spec is None or spec.origin is None:
        raise PlannerUnavailableError("the Fast Downward translator cannot be found")
    return Path(spec.origin).parents[2]


@functools.cache
def planner_version() -> str:
    """Return e.g. ``Fast Downward 26.6 (7ea275526)``; raise PlannerUnavailableError if absent."""
    paths = planner_paths()
    version_file = paths.driver_script.parent / "driver" / "version.py"
    found = _VERSION_LINE.search(version_file.read_text()) if version_file.is_file() else None
    version = f"Fast Downward {found.group(1) if found else 'unknown version'}"
    try:
        revision = subprocess.run(
            [str(paths.search_binary), "--internal-git-revision"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return version
    return f"{version} ({revision})" if revision else version
