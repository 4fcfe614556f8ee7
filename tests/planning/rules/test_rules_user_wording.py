"""The offline reader on wordings of people who are not us (issue 26, item 4): each shape here
was unread, or worse accounted as filler, before the reader's design read it."""

from __future__ import annotations

from pathlib import Path

import yaml

from app.planning.domains.spec import DomainSpec, load_domain, load_domain_dir
from app.planning.domains.yaml_text import load_yaml
from app.planning.draft import draft_domain, draft_yaml
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Extraction, ObjectDecl
from app.planning.rules import extract_with_rules, split_sentences
from app.planning.rules.extractor import RulesResult

DOMAINS = Path(__file__).resolve().parents[3] / "domains"

TRANSPORT = """
(define (domain transport)
  (:requirements :strips :typing)
  (:types location vehicle package - object)
  (:predicates (at ?x - object ?l - location) (road ?from - location ?to - location)
               (in ?p - package ?v - vehicle))
  (:action drive :parameters (?v - vehicle ?from - location ?to - location)
    :precondition (and (at ?v ?from) (road ?from ?to))
    :effect (and (at ?v ?to) (not (at ?v ?from)))))
"""


def _facts(result: RulesResult) -> tuple[set[str], set[str]]:
    return {str(f) for f in result.extraction.init}, {str(f) for f in result.extraction.goal}


def _codes(result: RulesResult, *, severity: Severity | None = None) -> dict[str, list[str]]:
    """Diagnostic codes → the sentences (subjects) they are about."""
    found: dict[str, list[str]] = {}
    for d in result.diagnostics:
        if severity is None or d.severity is severity:
            found.setdefault(d.code, []).append(d.subject[0] if d.subject else "")
    return found


def _drafted(pddl: str) -> DomainSpec:
    return draft_domain(pddl)[1]


def _refined(pddl: str, templates: dict[str, list[str]]) -> DomainSpec:
    """The drafted glossary with some predicates' templates reworded by hand, as a user does."""
    data = load_yaml(draft_yaml(pddl))
    assert isinstance(data, dict)
    for name, wordings in templates.items():
        data["predicates"][name] = {"meaning": wordings[0], "templates": wordings}
    return load_domain(pddl, yaml.safe_dump(data, sort_keys=False))


COUPLES = """
(define (domain couples)
  (:requirements :strips :typing)
  (:types couple guy girl - object)
  (:predicates (partners ?c - couple ?g - guy ?h - girl) (single ?g - guy) (inline ?x ?y ?z))
  (:action split :parameters (?c - couple ?g - guy ?h - girl)
    :precondition (partners ?c ?g ?h) :effect (and (not (partners ?c ?g ?h)) (single ?g))))
"""


def test_a_there_is_template_is_a_fact_before_it_is_a_count() -> None:
    # Two roads in one sentence read as counts of two nouns no glossary knows: "declares objects",
    # and every road silently dropped.
    spec = _drafted(TRANSPORT)
    result = extract_with_rules(spec, "There is a road from c1 to c2 and a road from c2 to c3. "
                                      "truck1 is at c1. The goal is that truck1 is at c3.")
    init, goal = _facts(result)
    assert {"(road c1 c2)", "(road c2 c3)"} <= init
    assert goal == {"(at truck1 c3)"}
    assert "sentence_filler" not in _codes(result)


def test_a_sentence_read_as_facts_that_gives_none_is_unread_not_filler() -> None:
    # A list of different kinds is refused (mixed_list): the clause was then accounted as
    # "states nothing new", though it states facts the extraction lacks.
    spec = load_domain_dir(DOMAINS / "grippers")
    sentence = "room1 and room2, and robot1 stay in room1"
    result = extract_with_rules(spec, f"Rooms: room1, room2. {sentence}.")
    codes = _codes(result)
    assert "mixed_list" in codes
    assert sentence in codes["unplaced_sentence"]
    assert sentence not in codes.get("sentence_filler", [])


def test_a_template_that_lists_its_slots_reads_a_list_with_or_without_the_oxford_comma() -> None:
    spec = _refined(COUPLES, {"partners": ["{0}, {1}, and {2} are partners"],
                              "inline": ["{0}, {1} and {2} are in line"]})
    result = extract_with_rules(spec, "couple0, guy0, and girl0 are partners. couple1, guy1 and "
                                      "girl1 are partners. x1, x2, and x3 are in line. x3, x2 and "
                                      "x1 are in line. Goal: guy0 is single.")
    init, goal = _facts(result)
    assert init == {"(partners couple0 guy0 girl0)", "(partners couple1 guy1 girl1)",
                    "(inline x1 x2 x3)", "(inline x3 x2 x1)"}
    assert goal == {"(single guy0)"}
    assert not _codes(result, severity=Severity.WARNING)
    # Each listed slot is one name: four names for three slots is unread, not guessed.
    four = extract_with_rules(spec, "x1, x2, x3, and x4 are in line.")
    assert four.extraction.init == ()
    assert "unplaced_sentence" in _codes(four)

HANOI = """
(define (domain discs)
  (:requirements :strips)
  (:predicates (clear ?x) (on ?x ?y) (smaller ?x ?y))
  (:action move :parameters (?disc ?from ?to)
    :precondition (and (smaller ?to ?disc) (on ?disc ?from) (clear ?disc) (clear ?to))
    :effect (and (clear ?from) (on ?disc ?to) (not (on ?disc ?from)) (not (clear ?to)))))
"""


def test_the_objects_are_declares_the_objects_of_an_untyped_domain() -> None:
    spec = _refined(HANOI, {"smaller": ["{0} is smaller than {1}"]})
    result = extract_with_rules(spec, "The objects are peg1, peg2 and d1. d1 is on peg1. d1 is "
                                      "smaller than peg2. peg2 is clear. d1 is clear. Goal: d1 "
                                      "is on peg2.")
    assert [o.name for o in result.extraction.objects] == ["peg1", "peg2", "d1"]
    assert "The objects are peg1, peg2 and d1" in _codes(result)["sentence_filler"]
    assert not _codes(result, severity=Severity.WARNING)
    # A typed domain's objects are typed from the facts, as any name the text mentions.
    grippers = extract_with_rules(load_domain_dir(DOMAINS / "grippers"),
                                  "Objects: room1, room2, ball1, robot1. robot1 is in room1. "
                                  "ball1 is in room1. Your goal is that ball1 is in room2.")
    assert {(o.name, o.type) for o in grippers.extraction.objects} == {
        ("room1", "room"), ("room2", "room"), ("ball1", "object"), ("robot1", "robot")}
    assert _facts(grippers) == ({"(at-robby robot1 room1)", "(at ball1 room1)"},
                                {"(at ball1 room2)"})


def test_a_letter_the_task_declares_is_a_name_not_an_article() -> None:
    spec = _refined(HANOI, {"smaller": ["{0} is smaller than {1}"]})
    text = "a is on b. c is on a. b is clear. c is clear. Goal: b is on c."
    result = extract_with_rules(spec, "The objects are a, b, c. " + text)
    assert _facts(result) == ({"(on a b)", "(on c a)", "(clear b)", "(clear c)"}, {"(on b c)"})
    assert not _codes(result, severity=Severity.WARNING)
    # Declared by an observation's objects, the same.
    seen = Extraction(objects=(ObjectDecl("a", "object"),), init=(), goal=())
    observed = extract_with_rules(spec, text, known=seen)
    assert "(on c a)" in _facts(observed)[0]
    # Undeclared, "a" stays the article: the sentences are unread, never read some other way.
    bare = extract_with_rules(spec, text)
    assert _facts(bare) == ({"(clear b)", "(clear c)"}, {"(on b c)"})
    assert {"a is on b", "c is on a"} <= set(_codes(bare)["unplaced_sentence"])

PARTS = """
(define (domain parts)
  (:requirements :strips :typing)
  (:types part surface)
  (:constants smooth rough polished - surface)
  (:predicates (surface-condition ?p - part ?s - surface) (scheduled ?p - part))
  (:action polish :parameters (?p - part ?s - surface)
    :precondition (surface-condition ?p ?s)
    :effect (and (not (surface-condition ?p ?s)) (surface-condition ?p polished) (scheduled ?p))))
"""


def test_an_attribute_reads_as_has_a_of_and_as_a_possessive() -> None:
    # Drafted: "the surface condition of {0} is {1}"; people also write the other two.
    spec = _drafted(PARTS)
    assert spec.glossary.predicates["surface-condition"].templates == (
        "the surface condition of {0} is {1}",)
    result = extract_with_rules(spec, "p1 has a surface condition of smooth. p2's surface "
                                      "condition is rough. Goal: p1 should have a surface "
                                      "condition of polished. p2's surface condition is not rough.")
    assert _facts(result) == (
        {"(surface-condition p1 smooth)", "(surface-condition p2 rough)"},
        {"(surface-condition p1 polished)", "(not (surface-condition p2 rough))"})
    assert not _codes(result, severity=Severity.WARNING)
    # Worded "has a ... of ..." by hand, the template reads "the ... of ... is ..." too.
    refined = _refined(PARTS, {"surface-condition": ["{0} has a surface condition of {1}"]})
    back = extract_with_rules(refined, "The surface condition of p1 is smooth.")
    assert _facts(back)[0] == {"(surface-condition p1 smooth)"}


def test_a_count_with_as_many_names_in_apposition_declares_them() -> None:
    # "There are 2 portables, o0 and o1" was unread (only read with facts after the names).
    spec = _drafted(TRANSPORT)
    result = extract_with_rules(spec, "There are 2 packages, p1 and p2. There are three "
                                      "locations, c1, c2 and c3. p1 is at c1. p2 is at c3.")
    assert {(o.name, o.type) for o in result.extraction.objects} == {
        ("p1", "package"), ("p2", "package"), ("c1", "location"), ("c2", "location"),
        ("c3", "location")}
    assert not _codes(result, severity=Severity.WARNING)
    # Fewer names than the count is no such declaration: unread, reported.
    fewer = extract_with_rules(spec, "There are 3 packages, p1 and p2.")
    assert "unplaced_sentence" in _codes(fewer)


def test_a_clause_that_leaves_out_its_subject_after_a_verb_gets_the_sentences_names() -> None:
    spec = _refined(PARTS, {"scheduled": ["{0} is scheduled", "{0} waits for a machine"]})
    result = extract_with_rules(spec, "p1 waits for a machine and has a surface condition of "
                                      "rough. p2 and p3 wait for a machine and have a surface "
                                      "condition of smooth.")
    assert _facts(result)[0] == {"(scheduled p1)", "(surface-condition p1 rough)",
                                 "(scheduled p2)", "(scheduled p3)",
                                 "(surface-condition p2 smooth)", "(surface-condition p3 smooth)"}
    assert not _codes(result, severity=Severity.WARNING)
    # A sentence that opens with no names has none to put back: unread, reported.
    bare = extract_with_rules(spec, "The part waits for a machine and has a surface condition "
                                    "of rough.")
    assert "unplaced_sentence" in _codes(bare)


def test_a_prose_line_that_ends_in_a_comma_goes_on_a_row_of_names_does_not() -> None:
    assert split_sentences("Nothing is on peg2,\npeg3 or d1. d1 is on peg1.") == [
        "Nothing is on peg2, peg3 or d1", "d1 is on peg1"]
    assert split_sentences("tile_0-1, tile_0-2,\ntile_1-1, tile_1-2,\n") == [
        "tile_0-1, tile_0-2", "tile_1-1, tile_1-2"]
    spec = _refined(HANOI, {"clear": ["{0} is clear", "nothing is on {0}"]})
    result = extract_with_rules(spec, "d1 is on peg1. Nothing is on peg2,\npeg3 or d1.")
    assert _facts(result)[0] == {"(on d1 peg1)", "(clear peg2)", "(clear peg3)", "(clear d1)"}
