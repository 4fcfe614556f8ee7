"""Small PDDL tasks several planning tests share (no tests here)."""

from __future__ import annotations

# Conditional effects: LM-cut refuses them, so an optimal search must fall back (test_solve_quality).
SWITCHES_DOMAIN = """
(define (domain switches)
  (:requirements :strips :typing :conditional-effects)
  (:types switch)
  (:predicates (on ?s - switch) (off ?s - switch) (done))
  (:action flip-on
    :parameters (?s - switch)
    :precondition (off ?s)
    :effect (and (on ?s) (not (off ?s)) (forall (?t - switch) (when (on ?t) (done))))))
"""
SWITCHES_PROBLEM = """
(define (problem two) (:domain switches)
  (:objects s1 s2 - switch)
  (:init (off s1) (off s2))
  (:goal (done)))
"""

# Tokens are used up, slots stay filled: with fewer tokens than slots the goal is reachable in
# the delete relaxation (so the search has to prove it unsolvable) but not in fact. With 20
# tokens the state space is far too large to exhaust, and the lazy search's open list grows
# by hundreds of entries an expansion: the quickest honest way to run a search out of memory.
TOKENS_DOMAIN = """
(define (domain tokens)
  (:requirements :strips :typing)
  (:types token slot)
  (:predicates (has ?t - token) (free ?s - slot) (filled ?s - slot))
  (:action use
    :parameters (?t - token ?s - slot)
    :precondition (and (has ?t) (free ?s))
    :effect (and (filled ?s) (not (free ?s)) (not (has ?t)))))
"""

# A small domain of our own for registration: lamps a robot switches on.
LAMPS_DOMAIN = """(define (domain lamps)
  (:requirements :strips :typing)
  (:types lamp)
  (:predicates (lit ?l - lamp) (dark ?l - lamp))
  (:action switch-on
    :parameters (?l - lamp)
    :precondition (dark ?l)
    :effect (and (lit ?l) (not (dark ?l)))))
"""
LAMPS_YAML = """id: lamps
title: Lamps
description: Lamps that a robot switches on.
planner:
  config: lama-first
types:
  lamp:
    meaning: a lamp with a switch
    nouns: [lamp, lamps]
predicates:
  lit:
    meaning: "{0} gives light"
    templates: ["{0} is lit", "{0} is on"]
  dark:
    meaning: "{0} gives no light"
    templates: ["{0} is dark", "{0} is off"]
actions:
  switch-on:
    meaning: turn a dark lamp on
    template: "switch on {0}"
example:
  task: |
    You have 1 lamp. l1 is dark. Your goal is to have the lamps lit. l1 should be lit.
  extraction:
    objects: [{name: l1, type: lamp}]
    init: [{predicate: dark, args: [l1]}]
    goal: [{predicate: lit, args: [l1]}]
"""
LAMPS_TASK = ("You have 2 lamps. l1 is dark. l2 is dark. Your goal is to light them. "
              "l1 should be lit. l2 should be lit.")

# A user's own domain, in no suite and with no picture of ours: drafted from its PDDL.
SHELVES_DOMAIN = """
(define (domain crate-shelving)
  (:requirements :strips :typing)
  (:types crate shelf)
  (:predicates (crate-at ?c - crate ?s - shelf) (empty ?s - shelf))
  (:action shift
    :parameters (?c - crate ?from - shelf ?to - shelf)
    :precondition (and (crate-at ?c ?from) (empty ?to))
    :effect (and (crate-at ?c ?to) (empty ?from) (not (crate-at ?c ?from)) (not (empty ?to)))))
"""
SHELVES_PROBLEMS = {
    "p01": """(define (problem one) (:domain crate-shelving)
  (:objects c1 - crate s1 s2 - shelf)
  (:init (crate-at c1 s1) (empty s2)) (:goal (crate-at c1 s2)))""",
    "p02": """(define (problem two) (:domain crate-shelving)
  (:objects c1 c2 - crate s1 s2 s3 - shelf)
  (:init (crate-at c1 s1) (crate-at c2 s2) (empty s3))
  (:goal (and (crate-at c1 s2) (crate-at c2 s1))))""",
}

# A domain with numeric action costs: a truck drives roads whose lengths a task states.
ROADS = """(define (domain roads)
  (:requirements :typing :action-costs)
  (:types location vehicle)
  (:predicates (road ?from ?to - location) (at ?v - vehicle ?l - location))
  (:functions (road-length ?from ?to - location) - number (total-cost) - number)
  (:action drive
    :parameters (?v - vehicle ?from ?to - location)
    :precondition (and (at ?v ?from) (road ?from ?to))
    :effect (and (not (at ?v ?from)) (at ?v ?to)
                 (increase (total-cost) (road-length ?from ?to)))))
"""
