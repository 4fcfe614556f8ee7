"""Prompt size per task: the exact messages ``fast`` and the baselines would send, estimated in
tokens with no LLM and no tokenizer (``app.llm.estimate_tokens``).

``fast`` is counted as the fast system builds its prompt: the observation's structured facts go
in as "already known" facts, text observations as text. The JSON Schema that travels as
``response_format`` is not counted (servers turn it into a grammar, not prompt text).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from statistics import fmean
from typing import Any

from app.benchmark.baselines import example_problem_pddl
from app.benchmark.suite import Suite, SuiteTask
from app.llm.tokens import estimate_tokens
from app.pipeline.observation import read_observation
from app.pipeline.prompts import (
    Message,
    extraction_messages,
    llm_pddl_messages,
    llm_plan_messages,
    observation_for_prompt,
)
from app.planning import DomainSpec

MEASURED = ("fast", "llm+p", "llm-as-planner")


def messages_tokens(messages: Sequence[Message]) -> int:
    return sum(estimate_tokens(m["content"]) for m in messages)


def prompt_messages(system: str, spec: DomainSpec, task: SuiteTask) -> list[Message]:
    """The messages ``system`` would send for this task (``fast``, ``llm+p``, ``llm-as-planner``)."""
    if system == "fast":
        known = read_observation(spec, task.observation)
        return extraction_messages(spec, task.text, observation_text=known.text,
                                   known=known.facts)
    observation = observation_for_prompt(task.observation)
    if system == "llm+p":
        return llm_pddl_messages(spec, task.text, example_problem_pddl(spec),
                                 observation_text=observation)
    if system == "llm-as-planner":
        return llm_plan_messages(spec, task.text, observation_text=observation)
    raise ValueError(f"no prompt to measure for system '{system}'")


@dataclass(frozen=True)
class PromptSizes:
    suite: str
    domain: str
    tokens: dict[str, tuple[int, ...]]
    """system → prompt tokens of each task, in suite order."""

    def mean(self, system: str) -> float:
        return fmean(self.tokens[system]) if self.tokens.get(system) else 0.0

    def to_json(self) -> dict[str, Any]:
        return {
            "suite": self.suite,
            "domain": self.domain,
            "tasks": len(next(iter(self.tokens.values()), ())),
            "mean": {s: round(self.mean(s), 1) for s in self.tokens},
            "per_task": {s: list(v) for s, v in self.tokens.items()},
            "fast_below_llm_p": self.mean("fast") < self.mean("llm+p"),
        }


def measure(suite: Suite, spec: DomainSpec) -> PromptSizes:
    """Prompt tokens of every task of the suite for each measured system."""
    return PromptSizes(suite.name, spec.id, {
        system: tuple(messages_tokens(prompt_messages(system, spec, t)) for t in suite.tasks)
        for system in MEASURED
    })


def markdown(sizes: Sequence[PromptSizes]) -> str:
    lines = ["| suite | domain | tasks | fast | llm+p | llm-as-planner | fast / llm+p |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for size in sizes:
        fast, plus = size.mean("fast"), size.mean("llm+p")
        ratio = f"{fast / plus:.2f}" if plus else "-"
        lines.append(f"| {size.suite} | {size.domain} | {len(size.tokens['fast'])} | {fast:.0f} | "
                     f"{plus:.0f} | {size.mean('llm-as-planner'):.0f} | {ratio} |")
    return "\n".join(lines) + "\n"
