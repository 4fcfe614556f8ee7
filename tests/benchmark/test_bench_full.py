"""``duplex bench --system full``: the fast system, then the real slow system on a job in the
bench's own SQLite database, through ``app.cli.main`` with real Fast Downward and two fake LLMs
over HTTP (a small fast one and a large slow one)."""

from __future__ import annotations

import json
import sqlite3
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import fakes.fake_llm as fake_llm_server
import pytest
from fakes.fake_llm import FakeLLM, Reply

from app.benchmark.slow_db import SLOW_DB_NAME
from app.cli import main
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_domain, parse_task, rename_problem_domain

fake_llm = fake_llm_server.fake_llm

BLOCKS = Path(__file__).resolve().parents[3] / "shared" / "bench" / "llmp" / "blocksworld"
TASKS = ("p02", "p03")
"""The fast model answers p03 truthfully (the fast path solves it); p02 needs the arm, so its
extraction without ``arm-empty`` cannot be solved. (Not p01: its goal already holds, which a
fast model's facts alone may no longer claim.)"""

pytestmark = pytest.mark.skipif(not BLOCKS.is_dir(), reason="the shared bench data is not here")


def truthful(task: str) -> dict[str, Any]:
    """The ground truth's facts as an extraction: what a perfect model would answer."""
    domain = (BLOCKS / "domain.pddl").read_text()
    problem = rename_problem_domain((BLOCKS / f"{task}.pddl").read_text(),
                                    parse_domain(domain).name)
    return Extraction.from_problem(parse_task(domain, problem).problem).to_json()


def without_arm_empty(task: str) -> dict[str, Any]:
    """The fast model's slip: the arm's state left out (the domain's nullary ``arm-empty``)."""
    extraction = truthful(task)
    init = [f for f in extraction["init"] if f["predicate"] != "arm-empty"]
    assert len(init) == len(extraction["init"]) - 1  # the fact was there to leave out
    return {**extraction, "init": init}


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    folder = tmp_path / "blocksworld"
    folder.mkdir()
    (folder / "domain.pddl").write_text((BLOCKS / "domain.pddl").read_text())
    for task in TASKS:
        for ext in ("nl", "pddl"):
            (folder / f"{task}.{ext}").write_text((BLOCKS / f"{task}.{ext}").read_text())
    return folder


@pytest.fixture
def slow_llm() -> Iterator[FakeLLM]:
    with FakeLLM() as fake:
        yield fake


@pytest.fixture
def fast_env(monkeypatch: pytest.MonkeyPatch, fake_llm: FakeLLM) -> FakeLLM:
    """The fast model configured (and no slow one): the fake answers each task's extraction."""
    for name in ("BASE_URL", "MODEL", "API_KEY"):
        monkeypatch.delenv(f"DUPLEX_FAST_LLM_{name}", raising=False)
        monkeypatch.delenv(f"DUPLEX_SLOW_LLM_{name}", raising=False)
    monkeypatch.setenv("DUPLEX_FAST_LLM_BASE_URL", fake_llm.url)
    monkeypatch.setenv("DUPLEX_FAST_LLM_MODEL", "small")
    monkeypatch.setenv("DUPLEX_LLM_MAX_RETRIES", "0")  # an unscripted call fails at once
    fake_llm.when("You have 3 blocks", Reply.json(without_arm_empty("p02")))  # p02's text only
    fake_llm.set_default(Reply.json(truthful("p03")))
    return fake_llm


def bench(capsys: pytest.CaptureFixture[str], *argv: str) -> list[dict[str, Any]]:
    code = main(["bench", *argv, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    data = json.loads(captured.out)
    return data if isinstance(data, list) else [data]


def test_full_repairs_what_fast_alone_fails(
    suite: Path, tmp_path: Path, fast_env: FakeLLM, slow_llm: FakeLLM,
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv("DUPLEX_SLOW_LLM_BASE_URL", slow_llm.url)
    monkeypatch.setenv("DUPLEX_SLOW_LLM_MODEL", "large")
    slow_llm.set_default(Reply.json({"analysis": "the arm's state is missing: it is empty",
                                     "extraction": truthful("p02")}))
    out = tmp_path / "out"
    fast, full = bench(capsys, str(suite), "--system", "fast", "--system", "full",
                       "--out", str(out))

    assert [p["status"] for p in fast["problems"]] == ["unsolvable", "solved"]
    # The fast model left one init fact out; the slow model's answer is the ground truth's.
    assert fast["problems"][0]["extraction_scores"]["init"]["recall"] == 0.8
    assert full["problems"][0]["extraction_scores"]["init"]["recall"] == 1.0
    assert fast["wrong_successes"] == full["wrong_successes"] == 0
    p02, p03 = full["problems"]
    assert p03["status"] == "solved" and p03["system_used"] == "fast"
    assert p03["fast_status"] == "ok" and p03["job_id"] is None and p03["rounds"] == 0
    assert p02["status"] == "solved" and p02["valid"] is True
    assert p02["system_used"] == "slow" and p02["rounds"] == 1
    assert p02["fast_status"] == "unsolvable"
    assert p02["plan_length"] == 6 and p02["repair_s"] > 0
    assert p02["llm_calls"] == 2 and p02["slow_llm_calls"] == 1
    assert 0 < p02["slow_prompt_tokens"] < p02["prompt_tokens"]
    assert (full["solved"], full["fast_solved"], full["fast_success_rate"]) == (2, 1, 0.5)

    # One repair call, to the slow model, which was told why the fast attempt failed: the
    # Level-3 diagnostics name the arm's missing state.
    (repair,) = slow_llm.completion_requests
    assert (repair.body or {})["model"] == "large"
    diagnostics = repair.last_user_message.split("Diagnostics:", 1)[1]
    assert "[invariant_violation]" in diagnostics and "(arm-empty)" in diagnostics
    assert [(r.body or {})["model"] for r in fast_env.completion_requests] == ["small"] * 4

    # The job is in the bench database under --out, its history as the service stores it.
    with sqlite3.connect(out / SLOW_DB_NAME) as db:
        job = db.execute("SELECT status, system, rounds_used FROM jobs WHERE id = ?",
                         (p02["job_id"],)).fetchone()
        attempts = db.execute("SELECT system, kind, outcome FROM attempts WHERE job_id = ? "
                              "ORDER BY seq", (p02["job_id"],)).fetchall()
    assert job == ("succeeded", "slow", 1)
    assert attempts == [("fast", "fast", "failed"), ("slow", "llm_repair", "succeeded")]

    # The paper's comparison: the fast half alone next to full, in the table.
    markdown = (out / "report.md").read_text()
    assert "| domain | fast | full (fast alone) | full |" in markdown
    assert "| blocksworld | 50.0 | 50.0 | 100.0 |" in markdown
    assert "1/2 (50.0 %)" in markdown


def test_without_a_slow_model_full_reports_the_fast_failure(
    suite: Path, tmp_path: Path, fast_env: FakeLLM, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))  # where the bench database goes
    (report,) = bench(capsys, str(suite), "--system", "full")
    p02, p03 = report["problems"]
    assert p03["status"] == "solved"
    # No repair can run: the job keeps the fast attempt's own reason (issue 14).
    assert p02["status"] == p02["fast_status"] == "unsolvable" and p02["valid"] is False
    assert p02["message"]
    assert p02["system_used"] == "fast" and p02["rounds"] == 0
    assert p02["slow_llm_calls"] == 0 and p02["job_id"]
    assert report["solved"] == report["fast_solved"] == 1
    assert not list(scratch.glob("duplex-bench-*"))  # no --out: the database is removed
