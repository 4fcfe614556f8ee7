"""The success chart: grouped bars of success rate by domain and system, as a PNG.

matplotlib is optional: without it ``success_chart`` raises ``ChartUnavailable`` and the caller
skips the chart with a warning. It is imported only here, with the non-interactive backend, so
the benchmark never needs a display.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from app.benchmark.table import SuccessTable


class ChartUnavailable(Exception):
    """matplotlib is not installed, so no chart can be drawn."""


def _pyplot() -> Any:
    try:
        matplotlib = importlib.import_module("matplotlib")
    except ImportError as exc:
        raise ChartUnavailable(
            "matplotlib is not installed: skipping the PNG chart (pip install matplotlib)"
        ) from exc
    matplotlib.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


def success_chart(table: SuccessTable, path: Path) -> None:
    """Draw success by domain (groups) and system (bars), plus the average, into ``path``."""
    plt = _pyplot()
    groups = [*table.domains, "average"]
    width = 0.8 / max(len(table.systems), 1)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(groups) * max(1, len(table.systems)) / 2),
                                    4.0))
    try:
        for index, system in enumerate(table.systems):
            values = [100 * table.rates.get((d, system), 0.0) for d in table.domains]
            values.append(100 * (table.average(system) or 0.0))
            xs = [g + (index - (len(table.systems) - 1) / 2) * width for g in range(len(groups))]
            ax.bar(xs, values, width, label=system)
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels(groups, rotation=30, ha="right")
        ax.set_ylabel("success rate (%)")
        ax.set_ylim(0, 105)
        ax.set_title("Plans valid on the ground truth, by domain and system")
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0))
        fig.tight_layout()
        fig.savefig(path, dpi=120)
    finally:
        plt.close(fig)
