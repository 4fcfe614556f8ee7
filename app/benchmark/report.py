"""Benchmark reports: the DUPLEX paper's table (domains x systems, with an average row, and a
cost column a system: the median cost ratio against the best known costs), per-task detail,
and the files ``duplex bench --out DIR`` writes (JSON, Markdown, PNG chart).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from app.benchmark.cost import RatioSummary
from app.benchmark.outcome import BenchReport
from app.benchmark.scores import SECTIONS, ExtractionScores
from app.benchmark.table import success_table

REPORT_JSON = "report.json"
REPORT_MD = "report.md"
CHART_PNG = "success.png"


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f}"


def _ratio(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def _num(value: Any, digits: int = 2) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def markdown(reports: Sequence[BenchReport], *, title: str = "Benchmark") -> str:
    """The success table (percent of tasks whose plan is valid on the ground truth, then each
    system's median cost ratio), then one table of per-task detail for every suite and system."""
    table = success_table(reports)
    lines = [f"# {title}", "", "Success rate (%), plan valid on the ground-truth problem; then "
             "cost: the median over the solved tasks of the plan's cost over the task's best "
             "known cost (the suite's optimum where it gives one, else the cheapest plan any "
             "system found in the run; 1.00 = as cheap as known). The average row's cost is the "
             "median over every domain's tasks.", ""]
    improved = sorted({f"{r.quality}, {_budget(r)} s a plan" for r in reports
                       if r.quality != "first"})
    if improved:
        lines[-1:] = ["Costs are of the plans held after the service's plan improvement "
                      f"(--quality {'; '.join(improved)}).", ""]
    costs = [f"{s} cost" for s in table.systems]
    lines.append("| domain | " + " | ".join([*table.systems, *costs]) + " |")
    lines.append("|---|" + "---:|" * (2 * len(table.systems)))
    for domain in table.domains:
        cells = [_pct(table.rates.get((domain, s))) for s in table.systems]
        cells += [_ratio(table.median_cost_ratio(domain, s)) for s in table.systems]
        lines.append(f"| {domain} | " + " | ".join(cells) + " |")
    averages = [_pct(table.average(s)) for s in table.systems]
    averages += [_ratio(table.overall_cost_ratio(s)) for s in table.systems]
    lines.append("| **average** | " + " | ".join(f"**{a}**" for a in averages) + " |")
    lines += ["", *trust_table(reports)]
    for report in reports:
        lines += ["", f"## {report.suite} — {report.system} (domain {report.domain})", "",
                  _solved_line(report), ""]
        full = report.fast_solved is not None
        headers = ["task", "status"] + (["answer by", "fast"] if full else [])
        headers += ["runs ok", "time s", "extract s", "plan s", "repair s", "LLM calls",
                    "prompt tok", "completion tok"]
        headers += ["slow LLM calls", "slow tok"] if full else []
        headers += ["rounds", "plan len", "optimal", "wrong success",
                    "objects P/R", "init P/R", "goal P/R", "cost", "best known", "cost ratio",
                    "first plan s", "best plan s"]
        searched = report.quality != "first"
        headers += ["improvements", "proven optimal", "lower bound"] if searched else []
        lines.append("| " + " | ".join(headers) + " |")
        lines.append("|---|---|" + "---|" * (2 if full else 0)
                     + "---:|" * (len(headers) - (4 if full else 2)))
        for problem in report.problems:
            row = problem.to_json()
            cells = [row["id"], row["status"]]
            if full:
                cells += [row["system_used"] or "", row["fast_status"] or ""]
            cells.append(f"{row['successes']}/{row['runs']}")
            cells += [_num(row[k]) for k in ("time_s", "extraction_s", "planning_s", "repair_s")]
            cells += [_num(row[k], 1) for k in ("llm_calls", "prompt_tokens",
                                                 "completion_tokens")]
            if full:
                cells += [_num(row["slow_llm_calls"], 1),
                          _num(row["slow_prompt_tokens"] + row["slow_completion_tokens"], 1)]
            cells += [_num(row["rounds"], 1), _num(row["plan_length"], 1), _num(row["gt_cost"])]
            cells.append(f"**{row['wrong_successes']}**" if row["wrong_successes"] else "0")
            cells += _pr_cells(problem.extraction_scores, pair=True)
            best = row["best_known_cost"]
            cells += [_num(row["cost"]),
                      "" if best is None else f"{best} ({row['best_known_source']})",
                      _num(row["cost_ratio"]), _num(row["time_to_first_s"]),
                      _num(row["time_to_best_s"])]
            if searched:
                proven = row["proven_optimal"]
                cells += [_num(row["improvements"], 1),
                          "" if proven is None else "yes" if proven else "no",
                          _num(row["lower_bound"])]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _budget(report: BenchReport) -> str:
    """The improvement budget of the report's runs, as written on the command line."""
    budget = next((r.quality_budget_s for p in report.problems for r in p.runs
                   if r.quality_budget_s is not None), None)
    return "-" if budget is None else f"{budget:g}"


def _pr_cells(scores: ExtractionScores | None, *, pair: bool = False) -> list[str]:
    """Precision and recall of each section, as two cells each or one ``P/R`` cell."""
    if scores is None:
        return ["-"] * (len(SECTIONS) * (1 if pair else 2))
    cells: list[str] = []
    for name in SECTIONS:
        section = getattr(scores, name)
        values = [f"{section.precision:.2f}", f"{section.recall:.2f}"]
        cells += ["/".join(values)] if pair else values
    return cells


def trust_table(reports: Sequence[BenchReport]) -> list[str]:
    """Wrong successes (an answered plan invalid on the ground truth, counted over every run)
    and extraction precision/recall against the ground truth, micro-averaged per suite."""
    lines = ["Wrong successes (a plan answered as success, invalid on the ground truth); "
             "successes corroborated by a complete second reading; refusals because the plan "
             "did not hold on it (cross-validation); false failures (a trust gate refused the "
             "ground truth's own facts); and extraction precision (P) / recall (R) against the "
             "ground-truth problem, micro-averaged over the suite's tasks.", "",
             "| suite | system | tasks | wrong successes | corroborated | cross-validation "
             "refusals | false failures | objects P | objects R | init P | init R | goal P | "
             "goal R |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for report in reports:
        cells = [report.suite, report.system, str(report.total), str(report.wrong_successes),
                 str(report.corroborated_successes), str(report.cross_validation_refusals),
                 str(report.false_failures), *_pr_cells(report.extraction_scores)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _solved_line(report: BenchReport) -> str:
    data = report.to_json()
    line = f"{data['solved']}/{report.total} solved ({100 * report.success_rate:.1f} %)"
    if "fast_solved" in data:
        line += (f"; the fast half alone: {data['fast_solved']}/{report.total} "
                 f"({100 * data['fast_success_rate']:.1f} %)")
    return line + "."


def _rounded(value: float | None) -> float | None:
    return None if value is None else round(value, 4)


def reports_json(reports: Sequence[BenchReport]) -> dict[str, Any] | list[dict[str, Any]]:
    """One report's object for one suite and system (DESIGN.md's shape), else a list of them."""
    data = [r.to_json() for r in reports]
    return data[0] if len(data) == 1 else data


def write_outputs(out: Path, reports: Sequence[BenchReport], *,
                  warn: Callable[[str], None] | None = None) -> list[Path]:
    """Write report.json, report.md, one JSON per suite and system, and the chart (when
    matplotlib is installed; otherwise ``warn`` is called with why). Returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for report in reports:
        path = out / f"{report.suite}-{report.system}.json"
        path.write_text(json.dumps(report.to_json(), indent=2), encoding="utf-8")
        written.append(path)
    table = success_table(reports)
    summary = {
        "reports": [r.to_json() for r in reports],
        "wrong_successes": sum(r.wrong_successes for r in reports),
        "success": {d: {s: round(table.rates[(d, s)], 4) for s in table.systems
                        if (d, s) in table.rates} for d in table.domains},
        "average": {s: None if table.average(s) is None else round(table.average(s) or 0.0, 4)
                    for s in table.systems},
        "median_cost_ratio": {d: {s: _rounded(table.median_cost_ratio(d, s))
                                  for s in table.systems if (d, s) in table.rates}
                              for d in table.domains},
        "cost_ratio": {s: RatioSummary.of(r for d in table.domains
                                          for r in table.cost_ratios.get((d, s), ())).to_json()
                       for s in table.systems},
    }
    (out / REPORT_JSON).write_text(json.dumps(summary, indent=2), encoding="utf-8")
    (out / REPORT_MD).write_text(markdown(reports), encoding="utf-8")
    written += [out / REPORT_JSON, out / REPORT_MD]
    from app.benchmark.chart import ChartUnavailable, success_chart

    try:
        success_chart(table, out / CHART_PNG)
        written.append(out / CHART_PNG)
    except ChartUnavailable as exc:
        if warn is not None:
            warn(str(exc))
    return written
