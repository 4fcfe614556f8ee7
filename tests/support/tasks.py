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
