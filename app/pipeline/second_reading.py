"""The second reading a model's extraction is held against (``app.planning.corroborate``).

Two readers: the offline rules, read beside every model call (they run while the model answers,
so they cost the request nothing it waits for), and, only for a goal that already holds where
the rules did not read the whole text, a second model call that sees the goal sentences alone.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

from app.llm.client import LLMCallRecord, LLMClient
from app.pipeline.observation import Observation, with_observation
from app.pipeline.prompts import goal_reread_messages
from app.planning import (
    DomainSpec,
    Extraction,
    PlanningError,
    SecondReading,
    check_extraction,
    extract_with_rules,
    second_reading,
)
from app.planning.domains import extraction_schema
from app.planning.rules import read_sentences


@dataclass(frozen=True)
class RulesReading:
    names: frozenset[str]
    """The object names the text gives (grounding reuses them)."""
    reading: SecondReading


def read_with_rules(spec: DomainSpec, task: str, observation: Observation) -> RulesReading:
    """The offline reader's reading of the task, planned as the pipeline would plan it (the
    observation's facts merged in), and the names it found."""
    text = task if not observation.text else f"{task}\n{observation.text}"
    result = extract_with_rules(spec, text, known=observation.facts)
    raw = with_observation(result.extraction, observation)
    return RulesReading(result.names, second_reading(spec, result, raw))


def goal_part(task: str) -> str:
    """The task's goal sentences, as the reader splits them ("" when it finds none)."""
    return ". ".join(s.text for s in read_sentences(task) if s.goal and s.text.strip())


@dataclass(frozen=True)
class GoalReread:
    record: LLMCallRecord
    confirmed: bool
    why: str
    """Why the goal was not confirmed ("" when it was)."""


def _named_in(names: Iterable[str], text: str) -> bool:
    """Every name is written in ``text``, up to case and ``-``/``_``/space (as grounding reads)."""
    lower = text.lower()
    for name in names:
        parts = [re.escape(p) for p in re.split(r"[\s_\-]+", name.lower()) if p]
        if not parts or not re.search(r"(?<![\w-])" + r"[\s_\-]*".join(parts) + r"(?![\w-])", lower):
            return False
    return True


async def reread_goal(llm: LLMClient, spec: DomainSpec, task: str, goal: Extraction
                      ) -> GoalReread | None:
    """Ask the model to re-read the goal sentences alone; confirmed when it gives the same goal
    (Level-1 checked) and every object of it is named in those sentences. None when the text
    has no goal sentence to re-read (a goal copied from the init is never confirmed)."""
    text = goal_part(task)
    if not text:
        return None
    record = await llm.complete_json(goal_reread_messages(spec, text),
                                     schema=extraction_schema(spec.model), task_chars=len(text))
    if record.parsed is None:
        return GoalReread(record, False, record.error or record.parse_error or "no JSON answer")
    try:
        again = check_extraction(spec.model, record.parsed)
    except PlanningError as exc:
        return GoalReread(record, False, str(exc))
    ours, theirs = {str(f) for f in goal.goal}, {str(f) for f in again.extraction.goal}
    if ours != theirs:
        return GoalReread(record, False, "the re-read goal differs: " + ", ".join(sorted(ours ^ theirs)))
    if not _named_in({a for f in goal.goal for a in f.args}, text):
        return GoalReread(record, False, "the goal names objects no goal sentence names")
    return GoalReread(record, True, "")
