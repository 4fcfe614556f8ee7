"""What a search taken over from a dead process goes on with (``resumed_state``): the budget
less what each earlier process searched, and an end once nothing is left or it was taken over
too often (a task that kills its process each time is not searched again)."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from typing import Any

from app.pipeline.improve_recovery import MAX_RESUMES, resumed_state
from app.planning.improve import MIN_STEP_S

T0 = datetime(2026, 12, 25, 6, 0, tzinfo=UTC)


def _state(**extra: Any) -> dict[str, Any]:
    return {"state": "running", "quality": "improve", "budget_s": 10.0,
            "started_at": T0.isoformat(), "finished_at": None, "reason": None, "steps": 2,
            **extra}


def test_a_search_goes_on_with_the_budget_its_process_left() -> None:
    now = T0 + timedelta(seconds=40)
    state = resumed_state(_state(), stopped_at=T0 + timedelta(seconds=4), now=now)
    assert state["state"] == "running" and state["resumes"] == 1
    assert state["searched_s"] == 4.0 and state["resumed_at"] == now.isoformat()
    # Taken over again: the second process's search counts from its own start.
    again = resumed_state(state, stopped_at=now + timedelta(seconds=3),
                          now=now + timedelta(seconds=30))
    assert again["resumes"] == 2 and again["searched_s"] == 7.0


def test_a_search_with_nothing_left_ends_finished() -> None:
    stopped = T0 + timedelta(seconds=10 - MIN_STEP_S / 2)
    state = resumed_state(_state(), stopped_at=stopped, now=T0 + timedelta(seconds=60))
    assert state["state"] == "finished" and state.get("resumes", 0) == 0
    assert state["finished_at"] is not None and "budget" in state["reason"]


def test_a_search_taken_over_too_often_ends_interrupted() -> None:
    state = resumed_state(_state(resumes=MAX_RESUMES, resumed_at=T0.isoformat()),
                          stopped_at=T0 + timedelta(seconds=1), now=T0 + timedelta(seconds=5))
    assert state["state"] == "interrupted" and state["resumes"] == MAX_RESUMES
    assert f"stopped {MAX_RESUMES + 1} times" in state["reason"]
