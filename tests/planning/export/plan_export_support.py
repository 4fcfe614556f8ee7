"""Shared checks for the plan-export tests: the structured plan against the validator, and the
behaviour-tree XML against BehaviorTree.CPP's conventions."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from app.planning.downward.solve import Outcome, SolverLimits, solve
from app.planning.export import CompoundCondition, StructuredPlan, port_names, structured_plan
from app.planning.export.behavior_tree import COMPOUND_CONDITION_ID, CONDITION_PREFIX, TREE_ID
from app.planning.model.pddl import Atom, ParsedTask, parse_task
from app.planning.validate.validator import execute_plan, validate_plan

BENCH = Path(__file__).resolve().parents[3].parent / "shared" / "bench"
SUITES = sorted(p for p in (BENCH / "llmp").iterdir() if p.is_dir()) if BENCH.is_dir() else []

# A small ADL domain: conditional effects (one branch each way, and under a forall), an add that
# meets a delete, a negative and an equality precondition, a forall/or precondition.
LAMPS_DOMAIN = """
(define (domain lamps)
  (:requirements :strips :typing :negative-preconditions :equality :conditional-effects
                 :universal-preconditions :disjunctive-preconditions)
  (:types lamp)
  (:predicates (lit ?l - lamp) (broken ?l - lamp) (checked ?l - lamp) (done))
  (:action toggle
    :parameters (?l - lamp)
    :precondition (not (broken ?l))
    :effect (and (when (lit ?l) (not (lit ?l))) (when (not (lit ?l)) (lit ?l))))
  (:action inspect-all
    :parameters ()
    :effect (forall (?l - lamp) (when (broken ?l) (checked ?l))))
  (:action refresh
    :parameters (?l - lamp)
    :precondition (lit ?l)
    :effect (and (not (lit ?l)) (lit ?l)))
  (:action swap
    :parameters (?x ?y - lamp)
    :precondition (and (not (= ?x ?y)) (lit ?x))
    :effect (and (not (lit ?x)) (lit ?y)))
  (:action finish
    :parameters ()
    :precondition (forall (?l - lamp) (or (lit ?l) (not (broken ?l))))
    :effect (done)))
"""
LAMPS_PROBLEM = """
(define (problem two) (:domain lamps)
  (:objects a b - lamp)
  (:init (lit a) (broken b))
  (:goal (and (done) (checked b) (not (checked a)))))
"""
LAMPS_PLAN = ("(toggle a)", "(toggle a)", "(inspect-all)", "(refresh a)", "(swap a b)", "(finish)")


def domain_file(suite: Path) -> Path:
    # tyreworld's domain.pddl uses undeclared constants; its ground truths go with this one.
    constants = suite / "domain_constants.pddl"
    return constants if constants.is_file() else suite / "domain.pddl"


def problem_file(suite: Path, name: str) -> Path:
    without = suite / "gt_without_constants" / f"{name}.pddl"
    return without if without.is_file() else suite / f"{name}.pddl"


def solved(
    suite: Path, name: str, time_limit_s: float = 10.0
) -> tuple[ParsedTask, tuple[str, ...]] | None:
    """Solve a ground-truth problem with the service's planner; None when not within the limit."""
    domain, problem = domain_file(suite).read_text(), problem_file(suite, name).read_text()
    result = solve(domain, problem, limits=SolverLimits(time_limit_s=time_limit_s))
    if result.outcome is not Outcome.SOLVED:
        return None
    return parse_task(domain, problem), result.plan


def _holds(atom: Atom, negated: bool, state: frozenset[Atom]) -> bool:
    true = atom.args[0] == atom.args[1] if atom.predicate == "=" else atom in state
    return true != negated


def check_against_validator(task: ParsedTask, plan: tuple[str, ...]) -> StructuredPlan:
    """Build the structured plan and check it against the validator and the problem's goal."""
    sp = structured_plan(task, plan)
    assert [s.pddl for s in sp.steps] == list(plan)
    assert sp.cost == validate_plan(task, plan).cost
    replayed = set(sp.initial_state)
    for k, step in enumerate(sp.steps, start=1):
        before, after = sp.state_at(k - 1), sp.state_at(k)
        # The validator's own run of the prefix ends in the same state.
        assert execute_plan(task, plan[:k]).final_state == sp.states[k], f"state after step {k}"
        for condition in step.preconditions:
            if not isinstance(condition, CompoundCondition):
                assert _holds(condition.atom, condition.negated, before), f"step {k}: {condition}"
        assert after == (before - set(step.deletes)) | set(step.adds)
        replayed = (replayed - set(step.removed)) | set(step.added)
        assert replayed == after, f"the diff of step {k} does not give its state"
    assert task.problem.goal is not None
    final = sp.state_at(len(sp.steps))
    unmet = [str(g) for g in task.problem.goal if not _holds(g.atom, g.negated, final)]
    assert not unmet, unmet
    return sp


# --- BehaviorTree.CPP's XML conventions ---------------------------------------------------------


def _is_port_name(name: str) -> bool:
    """BehaviorTree.CPP's IsAllowedPortName: a letter first, not a reserved attribute."""
    return bool(name) and name[0].isalpha() and name not in {"name", "ID", "_autoremap"}


def _ports(element: ET.Element) -> dict[str, str]:
    return {k: v for k, v in element.attrib.items() if k not in {"ID", "name"}}


def check_tree_conventions(xml: str, sp: StructuredPlan, checks: bool) -> None:
    """Check the XML the way BehaviorTree.CPP's parser reads it: the v4 root, one main tree, one
    Action per step in order with its ports and values, every port declared in TreeNodesModel."""
    root = ET.fromstring(xml)
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    assert root.get("main_tree_to_execute") == TREE_ID
    trees = root.findall("BehaviorTree")
    assert [t.get("ID") for t in trees] == [TREE_ID] and len(trees[0]) == 1
    models = root.findall("TreeNodesModel")
    assert len(models) == 1
    declared = {
        (m.tag, m.get("ID")): [p.get("name") for p in m.findall("input_port")] for m in models[0]
    }
    assert all(p.tag == "input_port" for m in models[0] for p in m)
    used: dict[tuple[str, str | None], set[str]] = {}
    actions = [e for e in trees[0].iter() if e.tag == "Action"]
    for element in trees[0].iter():
        if element.tag in {"Action", "Condition"}:
            ports = _ports(element)
            assert all(_is_port_name(p) for p in ports), ports
            assert not any(v.startswith("{") and v.endswith("}") for v in ports.values())
            used.setdefault((element.tag, element.get("ID")), set()).update(ports)
    assert set(used) == set(declared), "TreeNodesModel declares exactly the nodes used"
    for key, ports in used.items():
        assert ports == set(declared[key]), key
    assert len(actions) == len(sp.steps)
    for element, step in zip(actions, sp.steps, strict=True):
        assert element.get("ID") == step.action
        wanted = dict(zip(port_names([a.parameter for a in step.arguments]),
                          (a.value for a in step.arguments), strict=True))
        assert _ports(element) == wanted
    sequence = trees[0][0]
    assert sequence.tag == "Sequence"
    if not checks or not sp.steps:
        assert not any(e.tag == "Condition" for e in trees[0].iter())
        return
    for group, step in zip(sequence, sp.steps, strict=True):
        children = list(group)
        assert group.tag == "Sequence" and children[-1].tag == "Action"
        conditions = [c for c in step.preconditions
                      if isinstance(c, CompoundCondition) or c.atom.predicate != "="]
        assert len(children) == len(conditions) + 1
        for child, condition in zip(children, conditions, strict=False):
            if isinstance(condition, CompoundCondition):
                assert child.get("ID") == COMPOUND_CONDITION_ID
                assert child.get("pddl") == condition.pddl
                continue
            node = child
            if condition.negated:
                assert child.tag == "Inverter" and len(child) == 1
                node = child[0]
            assert node.tag == "Condition"
            assert node.get("ID") == CONDITION_PREFIX + condition.atom.predicate
            assert list(_ports(node).values()) == list(condition.atom.args)
