"""A least-recently-used cache keyed by texts, bounded by how much text it holds.

A count bound alone (``functools.lru_cache(maxsize=N)``) lets N large texts stay in memory,
with everything computed from them: N domains of a megabyte each, sent inline to
``/v1/solve``, would hold gigabytes of parsed objects. Here a text longer than
``max_entry_chars`` is not kept at all, and the oldest entries go once the kept texts add up to
more than ``max_chars``. Safe across threads (planner threads share it); a value is computed
outside the lock, so two threads may both compute one that neither found, and one result is
kept.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

V = TypeVar("V")


class TextCache(Generic[V]):
    def __init__(self, *, max_chars: int, max_entry_chars: int) -> None:
        if not 0 < max_entry_chars <= max_chars:
            raise ValueError("need 0 < max_entry_chars <= max_chars")
        self.max_chars = max_chars
        self.max_entry_chars = max_entry_chars
        self._entries: OrderedDict[str, V] = OrderedDict()
        self._chars = 0
        self._lock = threading.Lock()

    def get(self, text: str, compute: Callable[[str], V]) -> V:
        """The value for ``text``: kept, or ``compute(text)`` (kept if the text is small
        enough). An exception from ``compute`` propagates, and nothing is kept."""
        with self._lock:
            if text in self._entries:
                self._entries.move_to_end(text)
                return self._entries[text]
        value = compute(text)
        if len(text) > self.max_entry_chars:
            return value
        with self._lock:
            if text not in self._entries:
                self._entries[text] = value
                self._chars += len(text)
                while self._chars > self.max_chars:
                    oldest, _ = self._entries.popitem(last=False)
                    self._chars -= len(oldest)
            return self._entries[text]

    @property
    def chars(self) -> int:
        """The length of the texts kept, together."""
        with self._lock:
            return self._chars

    def __len__(self) -> int:
        with self._lock:
            return len(self._entries)
