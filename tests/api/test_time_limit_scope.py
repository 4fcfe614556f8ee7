"""What ``POST /v1/solve``'s ``time_limit`` covers (issue 27, item 8): the API docs say it, the
planner keeps it on a big task, and a timeout names the phase that ran out."""

from __future__ import annotations

import time

import pytest

from app.api.schemas import SolveRequest
from app.planning.downward.solve import Outcome, SolverLimits, solve

# Latency asserted with little slack: run alone, after ./test's parallel part.
pytestmark = pytest.mark.serial

LIGHTS = """
(define (domain lights) (:requirements :strips :typing) (:types lamp)
  (:predicates (off ?l - lamp) (on ?l - lamp))
  (:action switch :parameters (?l - lamp) :precondition (off ?l)
    :effect (and (on ?l) (not (off ?l)))))
"""
SLACK_S = 0.3
"""What the issue allows beyond the limit."""


def lights(count: int) -> str:
    names = [f"l{i}" for i in range(count)]
    return (f"(define (problem many) (:domain lights) (:objects {' '.join(names)} - lamp) "
            f"(:init {' '.join(f'(off {n})' for n in names)}) "
            f"(:goal (and {' '.join(f'(on {n})' for n in names)})))")


def test_the_api_docs_say_what_the_time_limit_covers() -> None:
    field = SolveRequest.model_json_schema()["properties"]["time_limit"]
    text = field["description"]
    assert "planner slot" in text and "translate and search" in text
    assert "not bounded by this limit" in text and "names the phase" in text


def test_a_big_task_keeps_the_planners_limit_and_says_the_translator_ran_out() -> None:
    problem = lights(25_000)  # the size: 0.8 MB of PDDL, under the API's 1 MB
    started = time.monotonic()
    result = solve(LIGHTS, problem, limits=SolverLimits(time_limit_s=1))
    took = time.monotonic() - started
    assert result.outcome is Outcome.TIMEOUT, result.message
    assert took < 1 + SLACK_S, took
    assert "the translator did not finish" in result.message


TOKENS = """
(define (domain tokens) (:requirements :strips :typing) (:types token slot)
  (:predicates (has ?t - token) (free ?s - slot) (filled ?s - slot))
  (:action use :parameters (?t - token ?s - slot) :precondition (and (has ?t) (free ?s))
    :effect (and (filled ?s) (not (free ?s)) (not (has ?t)))))
"""


def test_a_search_that_runs_out_of_time_says_so() -> None:
    # 20 tokens for 21 slots: quick to translate, far too many states to search in 1 s.
    objects = " ".join(f"t{i}" for i in range(20)) + " - token "
    objects += " ".join(f"s{i}" for i in range(21)) + " - slot"
    init = " ".join(f"(has t{i})" for i in range(20)) + " "
    init += " ".join(f"(free s{i})" for i in range(21))
    goal = " ".join(f"(filled s{i})" for i in range(21))
    problem = (f"(define (problem short) (:domain tokens) (:objects {objects}) (:init {init}) "
               f"(:goal (and {goal})))")
    started = time.monotonic()
    result = solve(TOKENS, problem, limits=SolverLimits(time_limit_s=1))
    assert result.outcome is Outcome.TIMEOUT, result.message
    assert time.monotonic() - started < 1 + SLACK_S
    assert "the search did not finish" in result.message
