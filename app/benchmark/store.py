"""Per-task results on disk, so an interrupted ``duplex bench --out DIR`` resumes where it stopped.

One small JSON file a run: ``DIR/tasks/<suite>/<system>/<task>.<run>.json``, written atomically
(temp file + rename), so a killed run never leaves a half-written result that looks finished.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

from app.benchmark.outcome import ERROR, TaskOutcome

# Suite, system and task names end up in paths; anything else than these becomes "_".
_UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]")


def _part(name: str) -> str:
    return _UNSAFE.sub("_", name) or "_"


class TaskStore:
    """Finished task runs under one output folder (or nowhere, for a run without ``--out``)."""

    def __init__(self, root: Path | None) -> None:
        self._root = root / "tasks" if root is not None else None

    def _path(self, suite: str, system: str, task_id: str, run: int) -> Path | None:
        if self._root is None:
            return None
        return self._root / _part(suite) / _part(system) / f"{_part(task_id)}.{run}.json"

    def load(self, suite: str, system: str, task_id: str, run: int) -> TaskOutcome | None:
        """A finished run, or None: never run, unreadable, or ended in ``error`` (rerun those)."""
        path = self._path(suite, system, task_id, run)
        if path is None or not path.is_file():
            return None
        try:
            outcome = TaskOutcome.from_json(json.loads(path.read_text(encoding="utf-8")))
        except (OSError, ValueError, KeyError, TypeError):
            return None
        return None if outcome.status == ERROR else outcome

    def save(self, suite: str, system: str, run: int, outcome: TaskOutcome) -> None:
        path = self._path(suite, system, outcome.id, run)
        if path is None:
            return
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            json.dump(outcome.to_json(), handle, indent=1)
        os.replace(tmp, path)
