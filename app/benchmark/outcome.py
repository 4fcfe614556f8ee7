"""What a benchmark run records: one ``TaskOutcome`` per run of a task, judged on the ground truth.

A task run ``--repeat N`` times becomes one ``TaskResult`` (its runs and their mean); a suite run
by one system becomes one ``BenchReport``, whose ``to_json`` is the ``duplex bench --json`` shape
of DESIGN.md: ``{"suite", "system", "total", "solved", "success_rate", "problems": [...]}``, plus
``wrong_successes``, the micro-averaged ``extraction_scores`` (``app.benchmark.scores``), and
each plan's cost against its task's best known cost (``app.benchmark.cost``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, fields
from statistics import fmean, median
from typing import Any

from app.benchmark.cost import BestKnown, RatioSummary, cost_ratio
from app.benchmark.scores import ExtractionScores, total

SOLVED = "solved"
INVALID_ON_GROUND_TRUTH = "invalid_on_ground_truth"
ERROR = "error"
"""The runner itself failed for this task (bad suite file, system unavailable): rerun on resume."""
READINGS_DISAGREE = "readings_disagree"
TRUST_REFUSALS = frozenset({READINGS_DISAGREE, "copied_example", "goal_already_true"})
"""The failure reasons of the trust gates (``app.outcomes.FailureReason``'s values)."""
FULL = "full"
"""The system whose report also tells how the fast half did alone (the paper compares them)."""


@dataclass(frozen=True)
class TaskOutcome:
    """One run of one task by one system."""

    id: str
    status: str
    """solved | invalid_on_ground_truth | <the system's failure reason> | error"""
    valid: bool
    """The plan is valid on the ground-truth problem with the suite's own domain."""
    time_s: float
    message: str = ""
    system_used: str | None = None
    extraction_s: float = 0.0
    planning_s: float = 0.0
    repair_s: float = 0.0
    llm_calls: int = 0
    """Every LLM call of the run, both systems' (so too the tokens)."""
    prompt_tokens: int = 0
    completion_tokens: int = 0
    rounds: int = 0
    slow_llm_calls: int = 0
    """The slow system's part of ``llm_calls`` (``full`` only; so too its tokens)."""
    slow_prompt_tokens: int = 0
    slow_completion_tokens: int = 0
    fast_status: str | None = None
    """``full`` only: ``ok`` when the fast attempt validated a plan, else its failure reason."""
    job_id: str | None = None
    """``full`` only: the slow job in the bench database (``--out DIR``), to replay it."""
    plan_length: int | None = None
    plan_cost: int | None = None
    """The plan's cost on the ground truth (its length in unit-cost domains)."""
    gt_cost: int | None = None
    """The optimal plan length where the suite knows it (DELTA's ``gt_cost``)."""
    extraction_scores: ExtractionScores | None = None
    """The facts the system planned with against the ground truth's; None where the system
    writes no facts (``llm-as-planner``) or the runner failed."""
    corroborated: bool | None = None
    """The answered plan also held on a complete second reading (the job's ``corroborated``);
    None where no second reading ran."""
    time_to_first_s: float | None = None
    """Seconds from the start of the run to the plan the system answered (valid or not); None:
    it answered none."""
    time_to_best_s: float | None = None
    """Seconds from the start of the run to the cheapest plan held: ``time_to_first_s``, unless
    ``--quality`` improved the answer (then to the last cheaper plan found)."""
    quality: str = "first"
    """``--quality``: ``first`` (the answer as it is), ``improve`` or ``optimal`` (the service's
    improvement searched on after a valid answer: ``app.benchmark.improve``). A run stored
    before it was kept is ``first``."""
    quality_budget_s: float | None = None
    """The improvement's budget (``--quality-budget``); None for ``first``."""
    quality_s: float = 0.0
    """Seconds the improvement searched (not in ``time_s``, the system's own time)."""
    improvements: int = 0
    """Cheaper plans the improvement found; ``plan_cost`` and ``plan_length`` are the last's."""
    proven_optimal: bool | None = None
    """The improvement proved the plan held optimal on the problem it searched (the system's);
    None where none searched."""
    lower_bound: int | None = None
    """No plan of the problem searched costs less (None: the improvement learnt no bound)."""

    @property
    def wrong_success(self) -> bool:
        """The system answered a plan as its success and that plan is invalid on the ground
        truth: the one outcome a planning service must never give."""
        return self.status == INVALID_ON_GROUND_TRUTH

    @property
    def cross_validation_refusal(self) -> bool:
        """Refused because the plan did not hold on the second reading."""
        return self.status == READINGS_DISAGREE

    @property
    def false_failure(self) -> bool:
        """Refused by a trust gate although the facts were the ground truth's exactly: the
        cost of the gates, which should be 0."""
        scores = self.extraction_scores
        return (self.status in TRUST_REFUSALS and scores is not None
                and all(getattr(scores, name).precision == getattr(scores, name).recall == 1.0
                        for name in ("objects", "init", "goal")))

    def to_json(self) -> dict[str, Any]:
        data = {f.name: _rounded(getattr(self, f.name)) for f in fields(self)}
        scores = self.extraction_scores
        return {**data, "wrong_success": self.wrong_success,
                "extraction_scores": None if scores is None else scores.to_json()}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> TaskOutcome:
        """Read back what ``to_json`` wrote (unknown keys ignored). Raises ``KeyError``/
        ``TypeError``/``ValueError``."""
        known = {f.name for f in fields(cls)}
        values = {k: v for k, v in data.items() if k in known}
        if "time_to_first_s" not in data and data.get("plan_length") is not None:
            # Stored before the times were kept: the answer came at the end of the run.
            values["time_to_first_s"] = values["time_to_best_s"] = data["time_s"]
        scores = values.get("extraction_scores")
        values["extraction_scores"] = None if scores is None else ExtractionScores.from_json(scores)
        return cls(**values)


def mean_cost(runs: Iterable[TaskOutcome]) -> float | None:
    """The mean ground-truth cost of the valid plans among ``runs`` (None: none is valid)."""
    costs = [r.plan_cost for r in runs if r.valid and r.plan_cost is not None]
    return fmean(costs) if costs else None


def _rounded(value: Any) -> Any:
    return round(value, 4) if isinstance(value, float) else value


@dataclass(frozen=True)
class TaskResult:
    """Every run of one task; the JSON entry is the first run's record with the runs' means."""

    id: str
    runs: tuple[TaskOutcome, ...]
    best_known: BestKnown | None = None
    """The task's best known cost in this run (``app.benchmark.best_known.with_best_known``)."""

    @property
    def cost(self) -> float | None:
        """The mean ground-truth cost of the runs' valid plans (None: no valid plan)."""
        return mean_cost(self.runs)

    @property
    def cost_ratio(self) -> float | None:
        return cost_ratio(self.cost, self.best_known)

    def mean_of_present(self, name: str) -> float | None:
        """The mean of a field over the runs that have it (None: none has)."""
        values = [float(v) for r in self.runs if (v := getattr(r, name)) is not None]
        return fmean(values) if values else None

    def cost_json(self) -> dict[str, Any]:
        """The cost fields of the task's JSON entry."""
        best, cost, ratio = self.best_known, self.cost, self.cost_ratio
        return {
            "cost": None if cost is None else _count(cost),
            "best_known_cost": None if best is None else best.cost,
            "best_known_source": None if best is None else str(best.source),
            "cost_ratio": None if ratio is None else round(ratio, 4),
        }

    @property
    def successes(self) -> int:
        return sum(1 for r in self.runs if r.valid)

    @property
    def success_rate(self) -> float:
        return self.successes / len(self.runs) if self.runs else 0.0

    @property
    def wrong_successes(self) -> int:
        return sum(1 for r in self.runs if r.wrong_success)

    @property
    def extraction_scores(self) -> ExtractionScores | None:
        """The runs' scores summed (micro-averaged over the runs)."""
        return total(r.extraction_scores for r in self.runs)

    @property
    def fast_success_rate(self) -> float:
        """Of ``full``'s runs, those the fast half solved alone: a plan valid on the ground
        truth, answered before any repair (the same fast attempt, so the comparison is paired)."""
        fast = sum(1 for r in self.runs if r.valid and r.system_used == "fast")
        return fast / len(self.runs) if self.runs else 0.0

    @property
    def status(self) -> str:
        """The most frequent status over the runs (``solved`` wins a tie)."""
        counts = Counter(r.status for r in self.runs)
        return max(counts, key=lambda s: (counts[s], s == SOLVED))

    def mean(self, name: str) -> float:
        return fmean(float(getattr(r, name)) for r in self.runs) if self.runs else 0.0

    def to_json(self) -> dict[str, Any]:
        first = self.runs[0].to_json()
        if len(self.runs) == 1:
            return {**first, "runs": 1, "successes": self.successes, "wrong_successes":
                    self.wrong_successes, **self.cost_json()}
        times = {name: None if (mean := self.mean_of_present(name)) is None else round(mean, 4)
                 for name in ("time_to_first_s", "time_to_best_s")}
        bounds = [r.lower_bound for r in self.runs if r.lower_bound is not None]
        searched = [r.proven_optimal for r in self.runs if r.proven_optimal is not None]
        scores = self.extraction_scores
        means = ("time_s", "extraction_s", "planning_s", "repair_s", "llm_calls",
                 "prompt_tokens", "completion_tokens", "rounds", "slow_llm_calls",
                 "slow_prompt_tokens", "slow_completion_tokens", "quality_s", "improvements")
        lengths = [r.plan_length for r in self.runs if r.plan_length is not None and r.valid]
        return {
            **first,
            "status": self.status,
            "valid": self.successes == len(self.runs),
            **{name: round(self.mean(name), 4) for name in means},
            "plan_length": round(fmean(lengths), 2) if lengths else first["plan_length"],
            "runs": len(self.runs),
            "successes": self.successes,
            "success_rate": round(self.success_rate, 4),
            "wrong_success": self.wrong_successes > 0,
            "wrong_successes": self.wrong_successes,
            "extraction_scores": None if scores is None else scores.to_json(),
            **times,
            # Only what every run showed: the weakest bound, a proof only if each proved it.
            "lower_bound": min(bounds) if bounds else None,
            "proven_optimal": all(searched) if searched else None,
            **self.cost_json(),
        }


@dataclass(frozen=True)
class BenchReport:
    """One suite run by one system."""

    suite: str
    system: str
    domain: str
    problems: tuple[TaskResult, ...] = ()

    @property
    def total(self) -> int:
        return len(self.problems)

    @property
    def solved(self) -> float:
        """Tasks solved; with repeats, the mean over the runs (so it may be fractional)."""
        return sum(p.success_rate for p in self.problems)

    @property
    def success_rate(self) -> float:
        return self.solved / self.total if self.total else 0.0

    @property
    def wrong_successes(self) -> int:
        """Runs whose answered plan is invalid on the ground truth (every run counts)."""
        return sum(p.wrong_successes for p in self.problems)

    @property
    def extraction_scores(self) -> ExtractionScores | None:
        """Micro-averaged over the tasks (and runs) that have scores."""
        return total(p.extraction_scores for p in self.problems)

    def _runs(self) -> list[TaskOutcome]:
        return [run for p in self.problems for run in p.runs]

    @property
    def corroborated_successes(self) -> int:
        """Runs solved with a plan that also held on a complete second reading."""
        return sum(1 for r in self._runs() if r.valid and r.corroborated is True)

    @property
    def cross_validation_refusals(self) -> int:
        return sum(1 for r in self._runs() if r.cross_validation_refusal)

    @property
    def false_failures(self) -> int:
        return sum(1 for r in self._runs() if r.false_failure)

    @property
    def cost_ratios(self) -> RatioSummary:
        """The tasks' cost ratios against their best known costs: how many, median, worst."""
        return RatioSummary.of(p.cost_ratio for p in self.problems)

    @property
    def quality(self) -> str:
        """The runs' ``--quality`` (``first`` for a report without runs)."""
        return next((r.quality for r in self._runs()), "first")

    @property
    def improved_tasks(self) -> int:
        """Tasks whose improvement found a cheaper plan in some run."""
        return sum(1 for p in self.problems if any(r.improvements for r in p.runs))

    @property
    def proven_optimal_tasks(self) -> int:
        """Solved tasks whose improvement proved the plan held optimal in every run."""
        return sum(1 for p in self.problems
                   if p.runs and all(r.valid and r.proven_optimal for r in p.runs))

    def median_time(self, name: str) -> float | None:
        """The median over the tasks of a time field's per-task mean (None: no task has it)."""
        values = [v for p in self.problems if (v := p.mean_of_present(name)) is not None]
        return round(median(values), 4) if values else None

    @property
    def fast_solved(self) -> float | None:
        """``full`` only: the tasks its fast half solved alone (None for any other system)."""
        if self.system != FULL:
            return None
        return sum(p.fast_success_rate for p in self.problems)

    def to_json(self) -> dict[str, Any]:
        data = {
            "suite": self.suite,
            "system": self.system,
            "domain": self.domain,
            "total": self.total,
            "solved": _count(self.solved),
            "success_rate": round(self.success_rate, 4),
            "wrong_successes": self.wrong_successes,
            "corroborated_successes": self.corroborated_successes,
            "cross_validation_refusals": self.cross_validation_refusals,
            "false_failures": self.false_failures,
        }
        scores = self.extraction_scores
        data["extraction_scores"] = None if scores is None else scores.to_json()
        ratios = self.cost_ratios.to_json()
        data.update(cost_ratio_tasks=ratios["tasks"], median_cost_ratio=ratios["median"],
                    max_cost_ratio=ratios["max"],
                    median_time_to_first_s=self.median_time("time_to_first_s"),
                    median_time_to_best_s=self.median_time("time_to_best_s"),
                    quality=self.quality, improved_tasks=self.improved_tasks,
                    proven_optimal_tasks=self.proven_optimal_tasks)
        fast = self.fast_solved
        if fast is not None:
            data["fast_solved"] = _count(fast)
            data["fast_success_rate"] = round(fast / self.total, 4) if self.total else 0.0
        return {**data, "problems": [p.to_json() for p in self.problems]}


def _count(solved: float) -> int | float:
    return int(solved) if float(solved).is_integer() else round(solved, 2)
