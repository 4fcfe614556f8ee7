"""Every sentence of a task is accounted for in the rules' reading: read (with its facts), filler
(why), or unread (a warning or error) - exactly one of them, on every shared and own task."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from app.planning.domains.spec import load_domain_dir
from app.planning.model.diagnostics import Severity
from app.planning.rules import SENTENCE_ACCOUNT, extract_with_rules, read_sentences

ROOT = Path(__file__).resolve().parents[3]
DOMAINS = ROOT / "domains"
BENCH = ROOT.parent / "shared" / "bench"
UNREAD = ("unplaced_sentence", "unread_goal_sentence")


def _texts() -> list[tuple[str, str, str]]:
    found = []
    for path in sorted((Path(__file__).parent / "reader_tasks").glob("*.yaml")):
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        found += [(data["domain"], t["id"], t["text"]) for t in data["tasks"]]
    for suite in [*sorted((BENCH / "llmp").glob("*")), BENCH / "visitall"]:
        if (DOMAINS / suite.name).is_dir():
            found += [(suite.name, p.stem, p.read_text()) for p in sorted(suite.glob("p*.nl"))[:3]]
    return found


TEXTS = _texts()


@pytest.mark.parametrize(("domain", "task", "text"), TEXTS, ids=[f"{d}-{t}" for d, t, _ in TEXTS])
def test_each_sentence_is_read_filler_or_unread_once(domain: str, task: str, text: str) -> None:
    result = extract_with_rules(load_domain_dir(DOMAINS / domain), text)
    told: dict[str, list[str]] = {}
    for d in result.diagnostics:
        if d.code in SENTENCE_ACCOUNT or (d.code in UNREAD and d.severity is not Severity.INFO):
            told.setdefault(d.subject[0], []).append(d.code)
    sentences = {s.text for s in read_sentences(text)}
    assert set(told) == sentences
    # A repeated sentence is told once per time it is written.
    written = [s.text for s in read_sentences(text)]
    assert all(len(codes) == written.count(t) for t, codes in told.items()), told


def test_a_read_sentence_says_its_facts_and_a_filler_why() -> None:
    text = ("You have 2 blocks. b1 is on the table. b2 is on b1. b2 is clear. The arm is empty. "
            "Your goal is to move the blocks. b1 should be on top of b2.")
    result = extract_with_rules(load_domain_dir(DOMAINS / "blocksworld"), text)
    account = {d.subject[0]: d for d in result.diagnostics if d.code in SENTENCE_ACCOUNT}
    assert account["b2 is on b1"].code == "sentence_read"
    assert account["b2 is on b1"].subject[1:] == ("(on b2 b1)",)
    assert "goal facts (on b1 b2)" in account["b1 should be on top of b2"].message
    assert account["Your goal is to move the blocks"].code == "sentence_filler"
    assert "opens the goal part" in account["Your goal is to move the blocks"].message
    assert account["You have 2 blocks"].code == "sentence_filler"
    assert all(d.severity is Severity.INFO for d in account.values())
