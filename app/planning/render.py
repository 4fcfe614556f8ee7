"""Say plans, facts and diagnostics in plain words, using the domain's glossary."""

from __future__ import annotations

import re

from app.planning.domains.glossary import Glossary, fill

_ATOM = re.compile(r"^\(\s*(not\s*\(\s*)?([^\s()]+)((?:\s+[^\s()]+)*)\s*\)?\s*\)$")
_COPULA = re.compile(r"\b(is|are|has|have|can|was|were)\b")


def split_atom(text: str) -> tuple[str, tuple[str, ...], bool]:
    """Split ``"(on b1 b2)"`` or ``"(not (on b1 b2))"`` into name, args and negation."""
    match = _ATOM.match(text.strip().lower())
    if not match:
        parts = text.strip("() ").split()
        return (parts[0] if parts else "", tuple(parts[1:]), False)
    return match.group(2), tuple(match.group(3).split()), bool(match.group(1))


def _negate(sentence: str) -> str:
    match = _COPULA.search(sentence)
    if match is None:
        return f"it is not the case that {sentence}"
    return sentence[: match.end()] + " not" + sentence[match.end():]


def say_fact(glossary: Glossary, predicate: str, args: tuple[str, ...], negated: bool = False) -> str:
    """Render a fact: ``on(b1, b2)`` → "b1 is on top of b2"; negated → "b1 is not on top of b2"."""
    gloss = glossary.predicates.get(predicate)
    if gloss is None:
        text = "(" + " ".join((predicate, *args)) + ")"
        return f"not {text}" if negated else text
    if negated:
        if gloss.negated_templates:
            return fill(gloss.negated_templates[0], args)
        return _negate(fill(gloss.templates[0], args))
    return fill(gloss.templates[0], args)


def say_false(glossary: Glossary, literal: str) -> str:
    """Say what is the case when ``literal`` (PDDL notation) does not hold:
    ``"(clear b1)"`` → "b1 is not clear"."""
    name, args, negated = split_atom(literal)
    return say_fact(glossary, name, args, negated=not negated)


def say_step(glossary: Glossary, step: str) -> str:
    """Render a plan step: ``"(unstack b1 b2)"`` → "unstack b1 from b2"."""
    name, args, _ = split_atom(step)
    gloss = glossary.actions.get(name)
    if gloss is None:
        return " ".join((name, *args))
    return fill(gloss.template, args)


GOAL_ALREADY_HOLDS = "The goal already holds: nothing needs to be done."


def say_plan(glossary: Glossary, steps: tuple[str, ...] | list[str]) -> list[str]:
    """Render a plan one line a step; the empty plan says why it is empty."""
    if not steps:
        return [GOAL_ALREADY_HOLDS]
    return [say_step(glossary, s) for s in steps]


def say_failure(glossary: Glossary, step_number: int, unsatisfied: tuple[str, ...]) -> str:
    """Render a validator failure: "step 3 fails: b1 is not clear"."""
    reasons = "; ".join(say_false(glossary, literal) for literal in unsatisfied)
    return f"step {step_number} fails: " + (reasons or "its preconditions do not hold")


def say_unmet_goals(glossary: Glossary, unmet: tuple[str, ...]) -> str:
    """Render a plan that runs through but misses the goal."""
    return "every step applies, but the goal is not reached: " + "; ".join(
        say_false(glossary, goal) for goal in unmet)
