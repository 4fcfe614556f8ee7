"""``duplex bench`` through ``app.cli.main``: real suites, real Fast Downward, the fake LLM over
HTTP for the LLM systems; JSON shape, Markdown and chart outputs, resume, repeat, CLI errors."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import fakes.fake_llm as fake_llm_server
import pytest
from fakes.fake_llm import FakeLLM, Reply
from support.tasks import SHELVES_DOMAIN, SHELVES_PROBLEMS

from app.cli import main
from app.planning.downward.solve import SolverLimits, solve
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_domain, parse_task, rename_problem_domain

fake_llm = fake_llm_server.fake_llm

BENCH = Path(__file__).resolve().parents[3] / "shared" / "bench"
BLOCKS = BENCH / "llmp" / "blocksworld"
SHARED_SUITES = [
    *(BENCH / "llmp" / d for d in ("barman", "blocksworld", "floortile", "grippers", "storage",
                                   "termes", "tyreworld")),
    BENCH / "visitall",
    *(BENCH / "delta" / d for d in ("pc", "clean", "dining", "office")),
]
SHAPE = {"suite", "system", "total", "solved", "success_rate", "problems", "wrong_successes",
         "extraction_scores"}
TASK_SHAPE = {"id", "status", "valid", "time_s", "extraction_s", "planning_s", "repair_s",
              "llm_calls", "prompt_tokens", "completion_tokens", "rounds", "plan_length",
              "gt_cost", "runs", "successes", "wrong_success", "wrong_successes",
              "extraction_scores"}
EXACT = {section: {"precision": 1.0, "recall": 1.0} for section in ("objects", "init", "goal")}


def precision_recall(scores: dict[str, Any] | None) -> dict[str, dict[str, float]] | None:
    """The ratios of an ``extraction_scores`` entry, without its counts."""
    if scores is None:
        return None
    return {name: {k: section[k] for k in ("precision", "recall")}
            for name, section in scores.items()}

pytestmark = pytest.mark.skipif(not BLOCKS.is_dir(), reason="the shared bench data is not here")


@pytest.fixture
def llm_env(monkeypatch: pytest.MonkeyPatch, fake_llm: FakeLLM, no_llm: None) -> FakeLLM:
    monkeypatch.setenv("DUPLEX_FAST_LLM_BASE_URL", fake_llm.url)
    monkeypatch.setenv("DUPLEX_FAST_LLM_MODEL", "small")
    return fake_llm


@pytest.fixture
def blocks(tmp_path: Path) -> Path:
    """A three-task blocksworld suite in a temporary folder (read from the shared data)."""
    suite = tmp_path / "blocksworld"
    suite.mkdir()
    (suite / "domain.pddl").write_text((BLOCKS / "domain.pddl").read_text())
    for task in ("p01", "p02", "p03"):
        for ext in ("nl", "pddl"):
            (suite / f"{task}.{ext}").write_text((BLOCKS / f"{task}.{ext}").read_text())
    return suite


def bench(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, Any, str]:
    code = main(["bench", *argv])
    captured = capsys.readouterr()
    data = json.loads(captured.out) if "--json" in argv and code == 0 else captured.out
    return code, data, captured.err


def test_oracle_and_rules_json_shape_markdown_and_chart(
    blocks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    out = tmp_path / "out"
    code, data, err = bench(capsys, str(blocks), "--system", "oracle", "--system", "rules",
                            "--time-limit", "20", "--out", str(out), "--json")
    assert code == 0
    assert isinstance(data, list) and [r["system"] for r in data] == ["oracle", "rules"]
    for report in data:
        assert set(report) >= SHAPE and report["suite"] == "blocksworld"
        assert report["total"] == 3 and report["solved"] == 3 and report["success_rate"] == 1.0
        assert [p["id"] for p in report["problems"]] == ["p01", "p02", "p03"]
        assert report["wrong_successes"] == 0
        assert precision_recall(report["extraction_scores"]) == EXACT
        for problem in report["problems"]:
            assert set(problem) >= TASK_SHAPE
            assert problem["status"] == "solved" and problem["valid"] is True
            assert problem["wrong_success"] is False
    # p01's goal already holds: the empty plan is the valid answer.
    assert data[0]["problems"][0]["plan_length"] == 0
    assert "6/6" in err and "blocksworld/rules p03" in err
    markdown = (out / "report.md").read_text()
    assert "| domain | oracle | rules |" in markdown
    assert "| blocksworld | 100.0 | 100.0 |" in markdown
    assert "| **average** | **100.0** | **100.0** |" in markdown
    # No second reading runs beside the rules themselves: nothing corroborated, nothing refused.
    assert ("| blocksworld | rules | 3 | 0 | 0 | 0 | 0 | 1.00 | 1.00 | 1.00 | 1.00 | 1.00 | 1.00 |"
            in markdown)
    summary = json.loads((out / "report.json").read_text())
    assert summary["success"] == {"blocksworld": {"oracle": 1.0, "rules": 1.0}}
    assert json.loads((out / "blocksworld-rules.json").read_text()) == data[1]
    assert (out / "success.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_suite_one_system_prints_one_object(
    blocks: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    code, data, _ = bench(capsys, str(blocks), "--json")
    assert code == 0 and isinstance(data, dict)
    assert data["system"] == "oracle" and set(data) >= SHAPE
    code, text, _ = bench(capsys, str(blocks))
    assert code == 0 and "blocksworld [oracle]: 3/3 solved (100%); 0 wrong successes" in text
    assert "extraction P/R objects 1.00/1.00, init 1.00/1.00, goal 1.00/1.00" in text


def test_resume_skips_finished_tasks_and_reruns_errors(
    blocks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    out = tmp_path / "out"
    assert bench(capsys, str(blocks), "--out", str(out), "--json")[0] == 0
    stored = out / "tasks" / "blocksworld" / "oracle"
    assert sorted(p.name for p in stored.iterdir()) == ["p01.0.json", "p02.0.json", "p03.0.json"]
    # Mark one stored run so that reading it back (not rerunning) is visible, and make another
    # an error, which a resume must run again.
    p02 = json.loads((stored / "p02.0.json").read_text())
    (stored / "p02.0.json").write_text(json.dumps({**p02, "message": "from the store"}))
    p03 = json.loads((stored / "p03.0.json").read_text())
    (stored / "p03.0.json").write_text(json.dumps({**p03, "status": "error", "valid": False}))
    code, data, err = bench(capsys, str(blocks), "--out", str(out), "--json")
    assert code == 0
    problems = {p["id"]: p for p in data["problems"]}
    assert problems["p02"]["message"] == "from the store"
    assert problems["p03"]["status"] == "solved"
    assert err.count("(cached)") == 2
    assert json.loads((stored / "p03.0.json").read_text())["status"] == "solved"


def test_repeat_runs_each_task_n_times_and_reports_the_mean(
    blocks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    out = tmp_path / "out"
    code, data, _ = bench(capsys, str(blocks), "--repeat", "2", "--out", str(out), "--json")
    assert code == 0
    assert all(p["runs"] == 2 and p["successes"] == 2 for p in data["problems"])
    assert data["success_rate"] == 1.0 and data["solved"] == 3
    # Both runs' facts count: p02's three objects twice.
    assert data["problems"][1]["extraction_scores"]["objects"]["truth"] == 6
    assert data["problems"][1]["wrong_success"] is False
    assert len(list((out / "tasks" / "blocksworld" / "oracle").iterdir())) == 6


def test_several_suites_are_rows_of_one_table(
    blocks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    grippers = tmp_path / "grippers"
    grippers.mkdir()
    source = BENCH / "llmp" / "grippers"
    (grippers / "domain.pddl").write_text((source / "domain.pddl").read_text())
    for ext in ("nl", "pddl"):
        (grippers / f"p01.{ext}").write_text((source / f"p01.{ext}").read_text())
    out = tmp_path / "out"
    code, data, _ = bench(capsys, str(blocks), str(grippers), "--out", str(out), "--json")
    assert code == 0 and [r["suite"] for r in data] == ["blocksworld", "grippers"]
    markdown = (out / "report.md").read_text()
    assert "| blocksworld | 100.0 |" in markdown and "| grippers | 100.0 |" in markdown


def test_without_matplotlib_the_chart_is_skipped_with_a_warning(
    blocks: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # makes `import matplotlib` fail
    out = tmp_path / "out"
    code, _, err = bench(capsys, str(blocks), "--out", str(out), "--json")
    assert code == 0
    assert "matplotlib is not installed" in err
    assert (out / "report.md").is_file() and not (out / "success.png").exists()


# --- CLI errors ---------------------------------------------------------------------------


def test_unknown_system_is_a_usage_error(
    blocks: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    code, _, err = bench(capsys, str(blocks), "--system", "gpt-planner")
    assert code == 2
    assert "unknown system 'gpt-planner'" in err and "llm+p" in err


@pytest.mark.parametrize("system", ["fast", "full", "llm-as-planner", "llm+p"])
def test_llm_systems_without_an_llm_name_the_variable(
    system: str, blocks: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    code, _, err = bench(capsys, str(blocks), "--system", system)
    assert code == 2
    assert f"system '{system}' needs an LLM" in err and "DUPLEX_FAST_LLM_BASE_URL" in err




def _shelves(tmp_path: Path, name: str = "shelving", texts: bool = False) -> Path:
    """The shelving suite: its domain and problems, and with ``texts`` each task said in the
    drafted templates as a pNN.nl of its own."""
    from app.planning.draft import draft_domain, say_task

    suite = tmp_path / name
    suite.mkdir()
    (suite / "domain.pddl").write_text(SHELVES_DOMAIN)
    _, spec = draft_domain(SHELVES_DOMAIN)
    for task, problem in SHELVES_PROBLEMS.items():
        (suite / f"{task}.pddl").write_text(problem)
        if texts:
            extraction = Extraction.from_problem(parse_task(SHELVES_DOMAIN, problem).problem)
            (suite / f"{task}.nl").write_text(say_task(spec, extraction))
    return suite


def test_a_suite_whose_domain_is_not_built_in_runs_on_a_glossary_drafted_for_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    """Problems without texts: each is said from its ground truth in the drafted templates,
    and the offline reader reads every one back (the glossary's round trip)."""
    code, data, err = bench(capsys, str(_shelves(tmp_path)), "--system", "oracle",
                            "--system", "rules", "--json")
    assert code == 0, err
    assert [(r["system"], r["solved"], r["total"], r["wrong_successes"]) for r in data] == [
        ("oracle", 2, 2, 0), ("rules", 2, 2, 0)]
    rules = data[1]
    assert precision_recall(rules["extraction_scores"]) == EXACT
    assert "no built-in domain 'shelving'" in err and "drafted from its domain PDDL" in err
    assert "id 'crate-shelving'" in err
    assert "2 were said from their ground truths" in err


def test_a_drafted_suite_with_texts_reads_the_texts_given(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    suite = _shelves(tmp_path, texts=True)
    (suite / "p02.nl").write_text("Nothing here is said in the domain's words.\n")
    code, data, err = bench(capsys, str(suite), "--system", "rules", "--json")
    assert code == 0, err
    problems = {p["id"]: p for p in data["problems"]}
    assert problems["p01"]["status"] == "solved"
    assert problems["p02"]["status"] != "solved" and not problems["p02"]["wrong_success"]
    assert "drafted" in err and "said from their ground truths" not in err


def test_a_folder_whose_problems_bring_their_own_domains_is_a_suite_a_problem(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    """As 34 IPC folders ship them: ``pNN-domain.pddl`` beside each ``pNN.pddl``."""
    folder = tmp_path / "own-domains"
    folder.mkdir()
    for task, problem in SHELVES_PROBLEMS.items():
        # Each problem's domain differs under one PDDL name: one glossary drafted for each,
        # the second under its suite's name (the full system looks a job's domain up by id).
        domain = SHELVES_DOMAIN.replace("(empty ?s - shelf)", f"(empty ?s - shelf) (seen-{task})")
        (folder / f"{task}-domain.pddl").write_text(domain)
        (folder / f"{task}.pddl").write_text(problem)
    code, data, err = bench(capsys, str(folder), "--system", "rules", "--json")
    assert code == 0, err
    assert [(r["suite"], r["solved"], r["total"]) for r in data] == [
        ("own-domains-p01", 1, 1), ("own-domains-p02", 1, 1)]
    assert "id 'crate-shelving'" in err and "id 'own-domains-p02'" in err


def test_a_named_domain_that_is_not_built_in_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    code, _, err = bench(capsys, str(_shelves(tmp_path)), "--domain", "no-such-domain")
    assert code == 2 and "no built-in domain 'no-such-domain'" in err


def test_a_suite_no_domain_can_be_drafted_for_is_left_out_of_a_run_of_several(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    numeric = tmp_path / "numeric"
    numeric.mkdir()
    (numeric / "domain.pddl").write_text(
        "(define (domain fuel) (:requirements :strips :numeric-fluents)"
        " (:predicates (at-home)) (:functions (fuel))"
        " (:action go :parameters () :precondition (>= (fuel) 1) :effect (at-home)))")
    (numeric / "p01.pddl").write_text(
        "(define (problem f) (:domain fuel) (:init (= (fuel) 3)) (:goal (at-home)))")
    alone, _, alone_err = bench(capsys, str(numeric))
    assert alone == 2 and "none could be drafted" in alone_err and ":numeric-fluents" in alone_err
    code, data, err = bench(capsys, str(numeric), str(_shelves(tmp_path)), "--json")
    assert code == 0, err
    assert (data["suite"], data["solved"]) == ("shelving", 2)  # one report: one object
    assert "left out: suite" in err and "numeric" in err


# --- the LLM baselines and full, against the fake LLM -------------------------------------


def _fenced_ground_truth(task: str) -> str:
    text = (BLOCKS / f"{task}.pddl").read_text()
    return f"Here is the problem:\n```pddl\n{rename_problem_domain(text, 'whatever')}\n```\n"


def _plan_for(task: str) -> list[str]:
    domain = (BLOCKS / "domain.pddl").read_text()
    problem = rename_problem_domain((BLOCKS / f"{task}.pddl").read_text(),
                                    parse_domain(domain).name)
    result = solve(domain, problem, limits=SolverLimits(time_limit_s=20))
    assert result.plan, result.message
    return list(result.plan)


def test_llm_plus_p_problems_naming_objects_the_task_does_not_are_refused(
    blocks: Path, llm_env: FakeLLM, capsys: pytest.CaptureFixture[str],
) -> None:
    invented = _fenced_ground_truth("p02").replace("(:objects", "(:objects b99 ", 1)
    assert "b99" in invented
    llm_env.queue(Reply.text(_fenced_ground_truth("p01")), Reply.text(invented),
                  Reply.text(_fenced_ground_truth("p03")))
    code, data, _ = bench(capsys, str(blocks), "--system", "llm+p", "--json")
    assert code == 0
    problem = data["problems"][1]
    assert problem["status"] == "ungrounded_extraction" and "'b99'" in problem["message"]
    assert data["problems"][2]["status"] == "solved"


def test_llm_plus_p_solves_the_problem_the_model_wrote(
    blocks: Path, llm_env: FakeLLM, capsys: pytest.CaptureFixture[str],
) -> None:
    llm_env.queue(Reply.text(_fenced_ground_truth("p01")), Reply.text(_fenced_ground_truth("p02")),
                  Reply.text("(define (problem broken"))
    code, data, _ = bench(capsys, str(blocks), "--system", "llm+p", "--json")
    assert code == 0
    statuses = [p["status"] for p in data["problems"]]
    # p01's goal already holds: a fast model's word for that is not taken (the trust rules).
    assert statuses == ["goal_already_true", "solved", "invalid_problem_pddl"]
    # The model wrote the ground truth for p01 and p02, and nothing readable for p03.
    assert [precision_recall(p["extraction_scores"]) for p in data["problems"][:2]] == [EXACT] * 2
    assert data["problems"][2]["extraction_scores"]["goal"] == {
        "precision": 0.0, "recall": 0.0, "matched": 0, "extracted": 0, "truth": 2}
    assert data["wrong_successes"] == 0
    assert all(p["llm_calls"] == 1 and p["prompt_tokens"] > 0 for p in data["problems"])
    prompt = llm_env.completion_requests[0].body or {}
    user = prompt["messages"][-1]["content"]
    assert "Example problem PDDL:" in user and "(define (problem example)" in user
    assert prompt.get("response_format") is None


def test_llm_as_planner_plans_are_judged_on_the_ground_truth(
    blocks: Path, llm_env: FakeLLM, capsys: pytest.CaptureFixture[str],
) -> None:
    good = _plan_for("p02")
    numbered = "Plan:\n" + "\n".join(f"{i}. {step}" for i, step in enumerate(good, 1))
    llm_env.queue(Reply.text("```\n```"), Reply.text(numbered),
                  Reply.text("\n".join(reversed(_plan_for("p03")))))
    code, data, _ = bench(capsys, str(blocks), "--system", "llm-as-planner", "--json")
    assert code == 0
    p01, p02, p03 = data["problems"]
    assert p01["status"] == "solved" and p01["plan_length"] == 0  # the goal already holds
    assert p02["status"] == "solved" and p02["plan_length"] == len(good)
    assert p03["status"] == "invalid_on_ground_truth" and "step 1" in p03["message"].lower()
    # The model answered a plan that does not work: a wrong success. It writes no facts.
    assert [p["wrong_success"] for p in data["problems"]] == [False, False, True]
    assert data["wrong_successes"] == 1
    assert data["extraction_scores"] is None and p01["extraction_scores"] is None


def _truthful(task: str) -> dict[str, Any]:
    domain = (BLOCKS / "domain.pddl").read_text()
    problem = rename_problem_domain((BLOCKS / f"{task}.pddl").read_text(),
                                    parse_domain(domain).name)
    return Extraction.from_problem(parse_task(domain, problem).problem).to_json()


def test_full_is_fast_when_fast_succeeds_and_says_when_slow_is_missing(
    blocks: Path, llm_env: FakeLLM, capsys: pytest.CaptureFixture[str],
) -> None:
    no_goal = {**_truthful("p03"), "goal": []}
    llm_env.queue(Reply.json(_truthful("p01")), Reply.json(_truthful("p02")), Reply.json(no_goal))
    llm_env.set_default(Reply.json(no_goal))  # whatever the slow system asks, if it runs
    code, data, _ = bench(capsys, str(blocks), "--system", "full", "--json")
    assert code == 0
    p01, p02, p03 = data["problems"]
    assert p02["status"] == "solved" and p02["system_used"] == "fast"
    # p01's goal already holds: the offline reader, which reads the whole text, confirms the
    # fast model's goal, so the empty plan is answered by the fast system, corroborated.
    assert p01["fast_status"] == "ok" and p01["valid"] is True and p01["plan_length"] == 0, p01
    assert p01["corroborated"] is True
    assert data["wrong_successes"] == 0 and data["false_failures"] == 0
    assert data["corroborated_successes"] == 2
    assert p03["status"] != "solved"
    # No slow model: the job keeps the fast attempt's reason, the goal it did not get.
    assert p03["status"] == "invalid_extraction"


def test_prompt_tokens_fast_is_smaller_than_llm_plus_p_on_every_shared_suite(
    capsys: pytest.CaptureFixture[str], no_llm: None,
) -> None:
    suites = [str(s) for s in SHARED_SUITES if s.is_dir()]
    code, data, err = bench(capsys, *suites, "--prompt-tokens", "--json")
    if code == 2 and "no built-in domain" in err:
        pytest.skip(f"a shared suite's domain is not in domains/ yet: {err.strip()}")
    assert code == 0, err
    assert len(data) == len(suites)
    for size in data:
        assert size["tasks"] == len(size["per_task"]["fast"]) > 0
        assert size["mean"]["fast"] < size["mean"]["llm+p"], size["suite"]
        assert all(t > 0 for t in size["per_task"]["llm+p"])
