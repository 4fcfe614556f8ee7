"""A one-line progress display on stderr, with no dependency: a bar on a terminal, lines elsewhere.

On a terminal the line is redrawn in place (``\\r``); piped to a file or captured by a test, each
finished task prints one line, so logs stay readable.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from app.benchmark.outcome import TaskOutcome

_BAR = 24


class Progress:
    def __init__(self, total: int, *, stream: TextIO | None = None,
                 enabled: bool = True) -> None:
        self.total = total
        self.done = 0
        self.solved = 0
        self._stream = stream if stream is not None else sys.stderr
        self._enabled = enabled
        self._tty = self._stream.isatty()
        self._started = time.monotonic()

    def step(self, label: str, outcome: TaskOutcome, *, cached: bool = False) -> None:
        """Record one finished task run and show it."""
        self.done += 1
        self.solved += outcome.valid
        if not self._enabled:
            return
        filled = _BAR * self.done // max(self.total, 1)
        bar = "#" * filled + "." * (_BAR - filled)
        mark = "ok" if outcome.valid else "--"
        how = "cached" if cached else f"{outcome.time_s:.1f} s"
        line = (f"[{bar}] {self.done}/{self.total} ({self.solved} ok, "
                f"{time.monotonic() - self._started:.0f} s) {mark} {label}: {outcome.status} "
                f"({how})")
        if self._tty:
            self._stream.write("\r\x1b[K" + line[:160])
            if self.done == self.total:
                self._stream.write("\n")
        else:
            detail = f" {outcome.message[:100]}" if outcome.message and not outcome.valid else ""
            self._stream.write(line + detail + "\n")
        self._stream.flush()
