"""Prometheus metrics in the text exposition format, without a client library.

One ``Metrics`` object per process, held by the resources object; counters and histograms are
keyed by label tuples. Only the few series the service needs.
"""

from __future__ import annotations

import threading
from collections import defaultdict
from dataclasses import dataclass, field

BUCKETS = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 120.0)

Labels = tuple[tuple[str, str], ...]


def _labels(labels: Labels) -> str:
    if not labels:
        return ""
    inner = ",".join(f'{k}="{v.replace(chr(92), chr(92) * 2).replace(chr(34), chr(92) + chr(34))}"'
                     for k, v in labels)
    return "{" + inner + "}"


@dataclass
class _Histogram:
    counts: list[int] = field(default_factory=lambda: [0] * len(BUCKETS))
    total: float = 0.0
    n: int = 0


class Metrics:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._counters: dict[str, dict[Labels, float]] = defaultdict(dict)
        self._hists: dict[str, dict[Labels, _Histogram]] = defaultdict(dict)
        self._help: dict[str, tuple[str, str]] = {}

    def inc(self, name: str, help_: str, value: float = 1.0, **labels: str) -> None:
        key = tuple(sorted(labels.items()))
        with self._lock:
            self._help.setdefault(name, ("counter", help_))
            series = self._counters[name]
            series[key] = series.get(key, 0.0) + value

    def observe(self, name: str, help_: str, value: float, **labels: str) -> None:
        key = tuple(sorted(labels.items()))
        with self._lock:
            self._help.setdefault(name, ("histogram", help_))
            hist = self._hists[name].setdefault(key, _Histogram())
            for i, bound in enumerate(BUCKETS):
                if value <= bound:
                    hist.counts[i] += 1
            hist.total += value
            hist.n += 1

    def render(self, gauges: dict[str, tuple[str, float]] | None = None) -> str:
        lines: list[str] = []
        with self._lock:
            for name, (kind, help_) in sorted(self._help.items()):
                lines += [f"# HELP {name} {help_}", f"# TYPE {name} {kind}"]
                if kind == "counter":
                    for key, value in sorted(self._counters[name].items()):
                        lines.append(f"{name}{_labels(key)} {value:g}")
                    continue
                for key, hist in sorted(self._hists[name].items()):
                    for bound, count in zip(BUCKETS, hist.counts, strict=True):
                        le = (*key, ("le", f"{bound:g}"))
                        lines.append(f"{name}_bucket{_labels(le)} {count}")
                    lines.append(f"{name}_bucket{_labels((*key, ('le', '+Inf')))} {hist.n}")
                    lines.append(f"{name}_sum{_labels(key)} {hist.total:g}")
                    lines.append(f"{name}_count{_labels(key)} {hist.n}")
        for name, (help_, value) in sorted((gauges or {}).items()):
            lines += [f"# HELP {name} {help_}", f"# TYPE {name} gauge", f"{name} {value:g}"]
        return "\n".join(lines) + "\n"
