"""Which quality and budget a job's improvement gets (app/pipeline/improve.py job_quality): the
request's, else the domain's ``planner:`` section, else the server's, the budget capped; and the
domain file's entries checked when it is loaded."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from app.pipeline.improve import ImproveContext, PrioritySlots, job_quality
from app.planning import DomainLibrary
from app.planning.domains import load_domain
from app.planning.domains.spec import DomainSpecError
from app.planning.improve import PlanQuality

FOLDER = Path(__file__).resolve().parents[2] / "domains" / "blocksworld"
PDDL = (FOLDER / "domain.pddl").read_text(encoding="utf-8")
YAML = (FOLDER / "domain.yaml").read_text(encoding="utf-8")
PLANNER = "planner:\n  config: lama-first\n"


def _yaml(extra: str) -> str:
    assert PLANNER in YAML
    return YAML.replace(PLANNER, PLANNER + extra)


def _ctx() -> ImproveContext:
    return ImproveContext(sessions=None,  # type: ignore[arg-type]  # job_quality reads no job
                          library=DomainLibrary({}), planner_slots=PrioritySlots(1),
                          memory_limit_mb=2048, default_quality=PlanQuality.IMPROVE,
                          default_budget_s=10.0, max_budget_s=60.0)


def test_the_request_wins_then_the_domain_then_the_server_and_the_budget_is_capped() -> None:
    plain = load_domain(PDDL, YAML)
    said = load_domain(PDDL, _yaml("  quality: optimal\n  quality_budget_s: 30\n"))
    assert (plain.quality, plain.quality_budget_s) == (None, None)
    assert (said.quality, said.quality_budget_s) == (PlanQuality.OPTIMAL, 30.0)
    ctx = _ctx()
    assert job_quality({}, plain, ctx) == (PlanQuality.IMPROVE, 10.0)
    assert job_quality({"quality": None, "quality_budget_s": None}, said, ctx) == (
        PlanQuality.OPTIMAL, 30.0)
    assert job_quality({"quality": "first", "quality_budget_s": 5}, said, ctx) == (
        PlanQuality.FIRST, 5.0)
    assert job_quality({"quality_budget_s": 600}, None, ctx) == (PlanQuality.IMPROVE, 60.0)
    assert job_quality(None, replace(plain, quality_budget_s=90.0), ctx)[1] == 60.0


@pytest.mark.parametrize("extra", ["  quality: best\n", "  quality_budget_s: 0\n",
                                   "  quality_budget_s: true\n", "  quality_budget_s: soon\n"])
def test_a_domain_file_with_a_bad_quality_entry_is_refused(extra: str) -> None:
    with pytest.raises(DomainSpecError, match=r"planner\.quality"):
        load_domain(PDDL, _yaml(extra))


async def test_an_improvement_takes_a_slot_only_in_a_quiet_moment_and_leaves_one_free() -> None:
    import asyncio

    from app.pipeline import improve

    slots = PrioritySlots(2)
    assert slots.free_for_background()  # nothing ran yet
    await slots.acquire()  # a first plan
    slots.release()
    assert not slots.free_for_background()  # it only just took a slot
    await asyncio.sleep(improve.QUIET_S)
    assert slots.free_for_background()
    await slots.acquire_background()  # not a first plan: the quiet goes on
    assert slots.busy == 1 and not slots.free_for_background()  # the last slot stays free
    slots.release()
    assert slots.free_for_background()
    single = PrioritySlots(1)
    assert single.free_for_background()  # one slot: no spare to keep
    await single.acquire_background()
    assert not single.free_for_background()
    single.release()
