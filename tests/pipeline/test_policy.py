"""``policy.decide``: the slow system's whole choice over a job's history, as a table."""

from __future__ import annotations

from typing import Any

import pytest

from app.config import BUILTIN_DOMAINS_DIR
from app.outcomes import FailureReason, RoundKind
from app.pipeline.policy import (
    NO_ROUND_LEFT,
    NO_SLOW_MODEL,
    FailedAttempt,
    JobState,
    Stop,
    decide,
)
from app.planning.check import check_extraction
from app.planning.domains.spec import DomainSpec, load_domain_dir
from app.planning.model.diagnostics import Severity

R = FailureReason
SPEC: DomainSpec = load_domain_dir(BUILTIN_DOMAINS_DIR / "blocksworld")

GOOD: dict[str, Any] = {
    "objects": [{"name": "b1", "type": "block"}, {"name": "b2", "type": "block"}],
    "init": [{"predicate": "ontable", "args": ["b1"]}, {"predicate": "ontable", "args": ["b2"]},
             {"predicate": "clear", "args": ["b1"]}, {"predicate": "clear", "args": ["b2"]},
             {"predicate": "handempty", "args": []}],
    "goal": [{"predicate": "on", "args": ["b1", "b2"]}],
}
DROPPABLE = {**GOOD, "init": [*GOOD["init"], {"predicate": "glued", "args": ["b1"]}]}
"""A fact Level 1 drops (no such predicate), leaving an extraction that passes it."""


def _failed(reason: FailureReason | None, raw: dict[str, Any] | None = None) -> FailedAttempt:
    if raw is None:
        return FailedAttempt(reason)
    checked = check_extraction(SPEC.model, raw)
    return FailedAttempt(reason, checked.extraction, raw,
                         tuple(d for d in checked.diagnostics if d.severity is Severity.ERROR))


def _state(last: FailedAttempt, *, rounds: int = 0, max_rounds: int = 4,
           done: frozenset[RoundKind] = frozenset(), slow: bool = True,
           message: str | None = "it failed") -> JobState:
    return JobState(model=SPEC.model, last=last, last_message=message, slow_rounds=rounds,
                    max_rounds=max_rounds, kinds_done=done, slow_model=slow)


TABLE: list[tuple[str, JobState, RoundKind | Stop]] = [
    ("a fast planner timeout is re-planned first",
     _state(_failed(R.PLANNER_TIMEOUT, GOOD)), RoundKind.REPLAN),
    ("a timeout after the replan goes to the slow model",
     _state(_failed(R.PLANNER_TIMEOUT, GOOD), rounds=1, done=frozenset({RoundKind.REPLAN})),
     RoundKind.LLM_REPAIR),
    ("what Level 1 could drop is planned without a model",
     _state(_failed(R.INVALID_EXTRACTION, DROPPABLE), slow=False),
     RoundKind.DETERMINISTIC_REPAIR),
    ("the deterministic repair runs once",
     _state(_failed(R.INVALID_EXTRACTION, DROPPABLE), rounds=1, slow=False,
            done=frozenset({RoundKind.DETERMINISTIC_REPAIR})),
     Stop(R.INVALID_EXTRACTION, "it failed", NO_SLOW_MODEL)),
    ("an unsolvable problem goes to the slow model",
     _state(_failed(R.UNSOLVABLE, GOOD)), RoundKind.LLM_REPAIR),
    ("without one it ends with its own reason and why no repair ran",
     _state(_failed(R.UNSOLVABLE, GOOD), slow=False),
     Stop(R.UNSOLVABLE, "it failed", NO_SLOW_MODEL)),
    ("with no message of its own, the reason no repair ran is the message",
     _state(_failed(R.UNSOLVABLE, GOOD), slow=False, message=None),
     Stop(R.UNSOLVABLE, NO_SLOW_MODEL, NO_SLOW_MODEL)),
    ("a job with no attempt and no model needs one",
     _state(_failed(None), slow=False, message=None),
     Stop(R.SLOW_MODEL_REQUIRED, NO_SLOW_MODEL, NO_SLOW_MODEL)),
    ("a cancelled last round ends the job cancelled",
     _state(_failed(R.CANCELLED, GOOD), rounds=2), Stop(R.CANCELLED, "cancelled")),
    ("used-up rounds end it exhausted, naming the last failure",
     _state(_failed(R.UNSOLVABLE, GOOD), rounds=4),
     Stop(R.ROUNDS_EXHAUSTED, "no valid plan after 4 repair round(s); last failure: unsolvable")),
    ("used-up rounds of an unreachable model end it with the model's fault",
     _state(_failed(R.SLOW_LLM_ERROR), rounds=4),
     Stop(R.SLOW_LLM_ERROR, "the slow model gave no usable revision in 4 round(s)")),
    ("no round allowed at all: the last attempt's own failure",
     _state(_failed(R.UNSOLVABLE, GOOD), max_rounds=0),
     Stop(R.UNSOLVABLE, "it failed", NO_ROUND_LEFT)),
    ("a reason this version does not know is repaired like any new failure",
     _state(_failed(None, GOOD), rounds=1), RoundKind.LLM_REPAIR),
]


@pytest.mark.parametrize(("state", "expected"), [(s, e) for _, s, e in TABLE],
                         ids=[name for name, _, _ in TABLE])
def test_decide(state: JobState, expected: RoundKind | Stop) -> None:
    assert decide(state) == expected

