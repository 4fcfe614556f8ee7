"""What an optimal search's log says of the optimum before it finishes.

Fast Downward's A* prints ``f = N, ... evaluated, ... expanded`` each time the smallest f-value
on its open list grows, the first time for the initial state (whose f is the heuristic's initial
value). With an admissible heuristic and reopening, as every optimal config in ``configs`` has,
that smallest f never exceeds the optimal cost, so the last such line is a lower bound on it,
also when the search is stopped by its time or memory limit.
"""

from __future__ import annotations

import re

__all__ = ["f_bound"]

_F_LINE = re.compile(r"^(?:\[t=[^\]]*\]\s*)?f = (\d+),", re.MULTILINE)


def f_bound(search_log: str) -> int | None:
    """Return the largest f-value an A* search reported reaching, or None when it reported none
    (it never started, or the log's tail kept no such line)."""
    values = [int(found.group(1)) for found in _F_LINE.finditer(search_log)]
    return max(values, default=None)
