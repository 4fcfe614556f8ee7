"""Counted objects as the series the worked example names them by: the rest of a count whose
start the text names is added, and count templates pair two counts by index; names that do not
fit are reported, never completed or paired."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.planning.domains.spec import DomainSpec, DomainSpecError, load_domain, load_domain_dir
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Fact, ObjectDecl
from app.planning.rules import extract_with_rules
from app.planning.rules.extractor import RulesResult

DOMAINS = Path(__file__).resolve().parents[3] / "domains"

BARMAN_HEAD = (
    "You have 1 shaker with 3 levels, {shots} shot glasses, {dispensers}. "
    "The shaker and shot glasses are clean, empty, and on the table. "
    "Your left and right hands are empty. "
)
RECIPES = (
    "The first ingredient of cocktail1 is ingredient1. The second ingredient of cocktail1 is "
    "ingredient3. The first ingredient of cocktail2 is ingredient2. The second ingredient of "
    "cocktail2 is ingredient3. Your goal is to make 2 cocktails. "
)


def _barman() -> DomainSpec:
    return load_domain_dir(DOMAINS / "barman")


def _codes(result: RulesResult, severity: Severity) -> list[str]:
    return [d.code for d in result.diagnostics if d.severity is severity]


def _shots(result: RulesResult) -> set[str]:
    """The shot glasses, and what may be one ("glass_a" is only known as a container)."""
    return {o.name for o in result.extraction.objects if o.type in ("shot", "container")}


def _task(goal: str, shots: int = 4, dispensers: str = "3 dispensers for 3 ingredients") -> str:
    return BARMAN_HEAD.format(shots=shots, dispensers=dispensers) + RECIPES + goal


def test_a_count_named_from_the_start_of_its_series_is_completed() -> None:
    result = extract_with_rules(_barman(), _task("shot1 contains cocktail1. shot2 contains "
                                                 "cocktail2. shot3 contains cocktail1."))
    assert _shots(result) == {"shot1", "shot2", "shot3", "shot4"}
    init = set(result.extraction.init)
    assert {Fact(p, ("shot4",)) for p in ("clean", "empty", "ontable")} <= init
    completed = [d for d in result.diagnostics if d.code == "count_completed"]
    assert len(completed) == 1 and completed[0].severity is Severity.INFO
    assert "shot4" in completed[0].message and completed[0].subject == ("shot4",)
    assert "count_mismatch" not in _codes(result, Severity.WARNING)


def test_a_count_named_out_of_order_and_with_gaps_is_completed_from_its_series() -> None:
    result = extract_with_rules(_barman(), _task("shot3 contains cocktail1. shot1 contains "
                                                 "cocktail2."))
    assert _shots(result) == {"shot1", "shot2", "shot3", "shot4"}
    completed = [d for d in result.diagnostics if d.code == "count_completed"]
    assert len(completed) == 1 and completed[0].subject == ("shot2", "shot4")


@pytest.mark.parametrize(
    ("goal", "named"),
    [
        # shot7 is no shot of 4: not of the series shot1 .. shot4.
        ("shot1 contains cocktail1. shot7 contains cocktail2.", {"shot1", "shot7"}),
        # Names of the text's own, not the example's series.
        ("glass_a contains cocktail1. glass_b contains cocktail2.", {"glass_a", "glass_b"}),
    ],
)
def test_names_off_the_series_are_reported_not_completed(goal: str, named: set[str]) -> None:
    result = extract_with_rules(_barman(), _task(goal))
    assert _shots(result) == named
    assert not any(f.args[0] not in named for f in result.extraction.init if f.predicate == "clean"
                   and f.args[0].startswith(("shot", "glass")))
    assert "count_mismatch" in _codes(result, Severity.WARNING)
    assert "count_completed" not in _codes(result, Severity.INFO)


def test_a_count_that_lists_its_names_is_not_completed() -> None:
    text = _task("shot1 contains cocktail1.").replace("4 shot glasses", "4 shot glasses: shot1, shot2")
    result = extract_with_rules(_barman(), text.replace(", 3 dispensers", ". You have 3 dispensers"))
    assert _shots(result) == {"shot1", "shot2"}
    assert "count_mismatch" in _codes(result, Severity.WARNING)


def test_a_count_template_pairs_a_completed_series_too() -> None:
    # ingredient1 .. ingredient3 named, 4 counted: ingredient4 completes it, then pairs.
    result = extract_with_rules(_barman(), _task("shot1 contains cocktail1.", shots=1,
                                                 dispensers="4 dispensers for 4 ingredients"))
    dispenses = {f for f in result.extraction.init if f.predicate == "dispenses"}
    assert dispenses == {Fact("dispenses", (f"dispenser{i}", f"ingredient{i}")) for i in (1, 2, 3, 4)}
    assert _codes(result, Severity.WARNING) == []


def test_a_count_template_pairs_two_counts_in_series_order() -> None:
    # The ingredients are first mentioned 1, 3, 2: the pairing goes by the series, not by mention.
    result = extract_with_rules(_barman(), _task("shot1 contains cocktail1.", shots=1))
    dispenses = {f for f in result.extraction.init if f.predicate == "dispenses"}
    assert dispenses == {Fact("dispenses", (f"dispenser{i}", f"ingredient{i}")) for i in (1, 2, 3)}
    assert _codes(result, Severity.WARNING) == []


@pytest.mark.parametrize(
    ("dispensers", "code"),
    [
        ("3 dispensers for 2 ingredients", "count_facts_unpaired"),
        # ingredient1, 3 and 5 named: not the series ingredient1 .. ingredient3.
        ("3 dispensers for 3 ingredients", "count_facts_unnamed"),
    ],
)
def test_counts_a_template_cannot_pair_are_reported(dispensers: str, code: str) -> None:
    text = _task("shot1 contains cocktail1.", shots=1, dispensers=dispensers)
    if code == "count_facts_unnamed":
        text = text.replace("cocktail2 is ingredient2", "cocktail2 is ingredient5")
    result = extract_with_rules(_barman(), text)
    assert not [f for f in result.extraction.init if f.predicate == "dispenses"]
    found = [d for d in result.diagnostics if d.code == code]
    assert len(found) == 1 and found[0].severity is Severity.WARNING
    assert dispensers in found[0].message


KEYS_PDDL = """
(define (domain keys)
  (:requirements :strips :typing)
  (:types key lock)
  (:predicates (opens ?k - key ?l - lock) (locked ?l - lock))
  (:action unlock :parameters (?k - key ?l - lock)
    :precondition (and (opens ?k ?l) (locked ?l))
    :effect (not (locked ?l))))
"""
KEYS_YAML = """
id: keys
title: Keys
description: Keys open locks.
types:
  key: {meaning: a key, nouns: [key, keys]}
  lock: {meaning: a lock, nouns: [lock, locks]}
predicates:
  opens: {meaning: "{0} opens {1}", templates: ["{0} opens {1}"], count_templates: ["{0} for {1}"]}
  locked: {meaning: "{0} is locked", templates: ["{0} is locked"]}
actions:
  unlock: {meaning: unlock a lock, template: "unlock {1} with {0}"}
example:
  task: "There are 2 keys for 2 locks. The locks are locked. Your goal is that lock-b is not locked."
  extraction:
    objects: [{name: key-a, type: key}, {name: key-b, type: key},
              {name: lock-a, type: lock}, {name: lock-b, type: lock}]
    init: [{predicate: opens, args: [key-a, lock-a]}, {predicate: opens, args: [key-b, lock-b]},
           {predicate: locked, args: [lock-a]}, {predicate: locked, args: [lock-b]}]
    goal: [{predicate: locked, args: [lock-b], negated: true}]
"""


def test_count_templates_and_series_are_the_glossarys_not_one_domains() -> None:
    spec = load_domain(KEYS_PDDL, KEYS_YAML.replace("key-a", "key1").replace("key-b", "key2")
                       .replace("lock-a", "lock1").replace("lock-b", "lock2"))
    text = ("There are 3 keys for 3 locks. lock1 and lock2 are locked. "
            "Your goal is that lock2 is not locked.")
    result = extract_with_rules(spec, text)
    # The locks are named from the start of their series (lock1, lock2): lock3 completes it.
    assert set(result.extraction.objects) == (
        {ObjectDecl(f"key{i}", "key") for i in (1, 2, 3)}
        | {ObjectDecl(f"lock{i}", "lock") for i in (1, 2, 3)}
    )
    assert {f for f in result.extraction.init if f.predicate == "opens"} == {
        Fact("opens", (f"key{i}", f"lock{i}")) for i in (1, 2, 3)
    }
    assert _codes(result, Severity.WARNING) == []


def test_a_count_template_must_name_each_argument_once() -> None:
    with pytest.raises(DomainSpecError, match="must name each"):
        load_domain(KEYS_PDDL, KEYS_YAML.replace('count_templates: ["{0} for {1}"]',
                                                 'count_templates: ["{0} for {0}"]'))
