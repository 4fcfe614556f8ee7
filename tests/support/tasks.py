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
