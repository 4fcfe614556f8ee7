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


BOOLEANS = """
(define (domain booleans) (:requirements :strips :typing)
  (:types host char boolean)
  (:constants yes no - boolean a o - char)
  (:predicates (prop-dc ?h - host ?b - boolean) (assignment ?h - host ?c - char)
               (done ?h - host))
  (:action finish :parameters (?h - host) :precondition (prop-dc ?h yes) :effect (done ?h)))
"""


def test_a_constant_that_is_an_english_word_is_a_name() -> None:
    # Before: "the prop dc of h1 is no" (caldera) and "the assignment of h1 is a" (flashfill's
    # char a) were unread: "no" and "a" were taken for words, though the domain declares them.
    problem = """(define (problem p) (:domain booleans) (:objects h1 h2 - host)
      (:init (prop-dc h1 no) (prop-dc h2 yes) (assignment h1 a) (assignment h2 o))
      (:goal (and (done h1))))"""
    _assert_exact(*_round_trip(BOOLEANS, problem))


NUMBERS = """
(define (domain numbers) (:requirements :strips :typing)
  (:types level queue)
  (:predicates (is-zero ?n - level) (inc ?a - level ?b - level) (size ?q - queue ?n - level))
  (:action grow :parameters (?q - queue ?a - level ?b - level)
    :precondition (and (size ?q ?a) (inc ?a ?b)) :effect (and (size ?q ?b) (not (size ?q ?a)))))
"""


def test_a_declared_name_that_a_template_states_as_a_property_is_a_name() -> None:
    # Before: "zero" of "{0} is zero" was never a name, so "There are 2 levels: zero and
    # one" declared it in vain and "zero is zero", "the inc of zero is one" were unread
    # (philosophers).
    _text, spec = draft_domain(NUMBERS)
    read = extract_with_rules(spec, "There are 2 levels: zero and one. The queues are q1 and "
                              "q2. zero is zero. the inc of zero is one. the size of q1 is zero. "
                              "Your goal is that the size of q2 is one.")
    assert [d.message for d in read.diagnostics if d.severity != Severity.INFO] == []
    assert {(f.predicate, f.args) for f in read.extraction.init} == {
        ("is-zero", ("zero",)), ("inc", ("zero", "one")), ("size", ("q1", "zero"))}
    # As "The shaker is clean, empty", the plain list states properties: it names nothing.
    read = extract_with_rules(spec, "The levels are zero and one. zero is zero.")
    assert ("zero", "level") not in {(o.name, o.type) for o in read.extraction.objects}


def test_names_the_plain_declaration_would_not_name_are_said_as_a_named_count() -> None:
    # Before: said "The numbers are zero and one", which the reader takes for properties of
    # the numbers (philosophers): unread, and every fact of zero with it.
    problem = """(define (problem p) (:domain numbers)
      (:objects zero one two - level q1 - queue)
      (:init (is-zero zero) (inc zero one) (inc one two) (size q1 zero))
      (:goal (and (size q1 two))))"""
    _text, spec = draft_domain(NUMBERS)
    truth = Extraction.from_problem(parse_task(NUMBERS, problem).problem)
    said = say_task(spec, truth)
    assert "There are 3 levels: zero, one and two." in said and "q1 is a queue." in said
    _assert_exact(*_round_trip(NUMBERS, problem))


def test_a_template_that_reads_a_declaration_of_a_type_gets_the_whole_name() -> None:
    # Before: "{0} is a queue {1}" (philosophers' is-a-queue) read "qs-0 is a queue state",
    # so qs-0 was typed a queue and the declaration stated nothing.
    domain = """(define (domain queues) (:requirements :strips :typing)
      (:types queue queuetype queue-state)
      (:predicates (is-a-queue ?q - queue ?t - queuetype) (head ?q - queue ?s - queue-state))
      (:action noop :parameters (?q - queue ?t - queuetype) :precondition (is-a-queue ?q ?t)
        :effect (and)))"""
    _text, spec = draft_domain(domain)
    assert spec.glossary.predicates["is-a-queue"].templates == ("{0} is is-a-queue {1}",)
    problem = """(define (problem p) (:domain queues)
      (:objects f1 - queue t1 - queuetype qs-0 - queue-state)
      (:init (is-a-queue f1 t1) (head f1 qs-0)) (:goal (and (head f1 qs-0))))"""
    _assert_exact(*_round_trip(domain, problem))


BLOCKS = """
(define (domain blocks) (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (ontable ?x))
  (:action unstack :parameters (?x ?y) :precondition (and (on ?x ?y) (clear ?x))
    :effect (and (clear ?y) (ontable ?x) (not (on ?x ?y)))))
"""


def test_plain_objects_are_listed_so_a_name_that_is_an_english_word_is_read() -> None:
    # Before: an untyped domain's objects were not declared, so the block "a" of the IPC
    # blocks was an article: "c is on a" and the goal "a is on b" were unread.
    problem = """(define (problem p) (:domain blocks) (:objects a b c)
      (:init (on c a) (ontable a) (clear c) (ontable b) (clear b))
      (:goal (and (on a b))))"""
    _text, spec = draft_domain(BLOCKS)
    said = say_task(spec, Extraction.from_problem(parse_task(BLOCKS, problem).problem))
    assert said.startswith("The objects are a, b and c.\n")
    _assert_exact(*_round_trip(BLOCKS, problem))


COSTS = """
(define (domain network) (:requirements :strips :typing :action-costs)
  (:types server size)
  (:predicates (at-server ?s - server) (link ?a - server ?b - server))
  (:functions (send-cost ?a - server ?b - server ?n - size) (total-cost))
  (:action move :parameters (?a - server ?b - server ?n - size)
    :precondition (and (at-server ?a) (link ?a ?b))
    :effect (and (at-server ?b) (not (at-server ?a)) (increase (total-cost) (send-cost ?a ?b ?n)))))
"""


def test_a_value_of_three_arguments_listed_with_commas_is_read() -> None:
    # Before: "the send cost of s1, s2 and n1 is 4" (data-network) was unread: the template's
    # comma had to follow a space.
    problem = """(define (problem p) (:domain network) (:objects s1 s2 - server n1 - size)
      (:init (at-server s1) (link s1 s2) (= (send-cost s1 s2 n1) 4) (= (total-cost) 0))
      (:goal (and (at-server s2))) (:metric minimize (total-cost)))"""
    truth, read, unread = _round_trip(COSTS, problem)
    _assert_exact(truth, read, unread)
    assert truth.numbers and set(read.numbers) == set(truth.numbers)


CARTS = """
(define (domain carts) (:requirements :strips :typing)
  (:types cart place)
  (:predicates (cart-at ?c - cart ?p - place) (pushed ?c - cart))
  (:action push :parameters (?c - cart ?p - place) :precondition (cart-at ?c ?p)
    :effect (pushed ?c)))
"""


def test_an_object_named_as_its_types_noun_is_declared() -> None:
    # Before: "cart is a cart" (tidybot's one cart) was reported unread: a name may not be a
    # noun of the glossary, lest "The carts are clean" declare one.
    problem = """(define (problem p) (:domain carts) (:objects cart - cart p1 p2 - place)
      (:init (cart-at cart p1)) (:goal (and (pushed cart))))"""
    _assert_exact(*_round_trip(CARTS, problem))


@needs_ipc
@pytest.mark.parametrize("suite", ["caldera-sat18", "flashfill-sat18", "philosophers",
                                   "tetris-sat14-strips", "tidybot-sat11-strips"])
def test_the_ipc_suites_once_misread_read_back_exactly(suite: str) -> None:
    folder = IPC / suite
    for problem in sorted(folder.glob("p[0-9][0-9].pddl")):
        own = folder / f"{problem.stem}-domain.pddl"
        domain = (own if own.is_file() else folder / "domain.pddl").read_text(encoding="utf-8")
        truth, read, unread = _round_trip(domain, problem.read_text(encoding="utf-8"))
        assert set(read.init) <= set(truth.init) and set(read.goal) <= set(truth.goal)
        _assert_exact(truth, read, unread)
