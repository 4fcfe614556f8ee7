"""The round trip of a drafted glossary (issue 26): a task's ground truth said in the drafted
templates (``say_task``) reads back with the offline reader as exactly that task. A task declares
its objects (and its domain its constants), so a declared name is read as a name however it is
spelled, even where it is an English or number word; every sentence is read or reported."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.planning.draft import draft_domain, say_task
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_task
from app.planning.rules import extract_with_rules

IPC = Path(__file__).resolve().parents[4] / "shared" / "bench" / "ipc-classical"
needs_ipc = pytest.mark.skipif(not IPC.is_dir(), reason="../shared/bench/ipc-classical is absent")


def _round_trip(domain: str, problem: str) -> tuple[Extraction, Extraction, list[str]]:
    """The task's truth, what the reader reads from it said in the drafted templates, and the
    sentences it reports unread."""
    _text, spec = draft_domain(domain, domain_id="round-trip")
    truth = Extraction.from_problem(parse_task(domain, problem).problem)
    result = extract_with_rules(spec, say_task(spec, truth))
    unread = [d.message for d in result.diagnostics if d.severity != Severity.INFO]
    return truth, result.extraction, unread


def _assert_exact(truth: Extraction, read: Extraction, unread: list[str]) -> None:
    assert unread == []
    assert set(read.objects) == set(truth.objects)
    assert set(read.init) == set(truth.init)
    assert set(read.goal) == set(truth.goal)


QUEUES = """
(define (domain queues) (:requirements :strips :typing)
  (:types queue message)
  (:predicates (settled ?q - queue) (head ?q - queue ?m - message))
  (:action settle :parameters (?q - queue) :precondition (head ?q ?q) :effect (settled ?q)))
"""


def test_a_name_ending_in_a_dash_is_read_as_it_is_spelled() -> None:
    # Before: "The queues are forks-0- and forks-1-" and every fact of them were unread
    # (philosophers, tetris's "nada-"): a name had to end in a letter or digit.
    problem = """(define (problem p) (:domain queues)
      (:objects forks-0- forks-1_ - queue fork - message)
      (:init (settled forks-0-) (head forks-1_ fork)) (:goal (and (settled forks-1_))))"""
    _assert_exact(*_round_trip(QUEUES, problem))
