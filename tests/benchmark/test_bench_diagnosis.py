"""``duplex bench --system diagnose``: delete initial facts of ground truths, keep the unsolvable
cases, and count how often the diagnostics name (and suggest) what was deleted."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.benchmark.diagnosis import deletions, names_predicate, without_fact
from app.benchmark.suite import load_suite
from app.cli import main
from app.planning.model.diagnostics import Diagnostic
from app.planning.model.pddl import Atom, parse_task

BLOCKS = Path(__file__).resolve().parents[3] / "shared" / "bench" / "llmp" / "blocksworld"

pytestmark = pytest.mark.skipif(not BLOCKS.is_dir(), reason="the shared bench data is not here")


@pytest.fixture
def blocks(tmp_path: Path) -> Path:
    suite = tmp_path / "blocksworld"
    suite.mkdir()
    (suite / "domain.pddl").write_text((BLOCKS / "domain.pddl").read_text())
    for task in ("p01", "p02"):
        for ext in ("nl", "pddl"):
            (suite / f"{task}.{ext}").write_text((BLOCKS / f"{task}.{ext}").read_text())
    return suite


def test_without_fact_deletes_one_initial_fact_whatever_its_case() -> None:
    text = "(define (problem p) (:domain d) (:objects a b)\n (:init (ON a b) ( clear a ))\n" \
           " (:goal (and (on a b) (clear a))))"
    cut = without_fact(text, Atom("on", ("a", "b")))
    assert "(ON a b)" not in cut and "(goal (and (on a b)" in cut.replace(":", "")
    assert "( clear a )" in cut


def test_deletions_are_every_fact_or_a_seeded_sample(blocks: Path) -> None:
    suite = load_suite(blocks)
    every = deletions(suite, 0)
    assert len(every) == sum(len(parse_task(suite.domain_text, t.ground_truth).problem.init)
                             for t in suite.tasks)
    sample = deletions(suite, 4, seed=7)
    assert len(sample) == 4 and sample == deletions(suite, 4, seed=7)
    assert set(sample) <= set(every)


def test_naming_a_predicate_means_writing_it_as_an_atom() -> None:
    found = (Diagnostic(3, "x", "none of (on-table ?o), (holding ?o) holds"),)
    assert names_predicate(found, "on-table") and names_predicate(found, "holding")
    assert not names_predicate(found, "on") and not names_predicate(found, "clear")


def test_bench_system_diagnose_reports_named_and_suggested(
        blocks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["bench", "--system", "diagnose", str(blocks), "--time-limit", "10",
                 "--out", str(out), "--json"]) == 0
    (report,) = json.loads(capsys.readouterr().out)
    assert report["suite"] == "blocksworld" and report["system"] == "diagnose"
    assert report["tried"] == len(report["cases"]) == 10
    kept = [c for c in report["cases"] if c["verdict"] in ("relaxed_unreachable",
                                                         "proven_unsolvable")]
    assert report["unsolvable"] == len(kept) > 0
    assert report["named"] == sum(c["named"] for c in kept) == len(kept)
    assert report["named_rate"] == 1.0 and report["suggested"] >= 1
    assert "| blocksworld | 10 |" in (out / "diagnosis.md").read_text()
    assert json.loads((out / "diagnosis.json").read_text()) == [report]


def test_bench_system_diagnose_runs_alone(blocks: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--system", "diagnose", "--system", "oracle", str(blocks)]) == 2
    assert "--system diagnose runs alone" in capsys.readouterr().err
