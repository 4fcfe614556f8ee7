"""The behaviour-tree export in the real BehaviorTree.CPP (v4, through ``behaviortreepy``).

behaviortreepy 0.1.4 registers every Python node with an empty ports list (its simple action and
condition builders take no ``PortsList``), and BehaviorTree.CPP refuses a node whose XML names a
port its registration lacks. So the real library checks our XML in two runs: as written, it must
fail only on that missing registration (every other part parses); with the port attributes
taken off the Action and Condition nodes (nothing else changed), it must load, and ticking it
must reach SUCCESS, running the steps in plan order and each check in the state before its step.
The ports themselves are checked by ``check_tree_conventions`` against the library's rules.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from typing import Any

import pytest
from plan_export_support import (
    LAMPS_DOMAIN,
    LAMPS_PLAN,
    LAMPS_PROBLEM,
    SUITES,
    check_tree_conventions,
    solved,
)

from app.planning.export import CompoundCondition, StructuredPlan, structured_plan, to_behavior_tree
from app.planning.export.behavior_tree import COMPOUND_CONDITION_ID, CONDITION_PREFIX
from app.planning.export.preconditions import split_precondition
from app.planning.model.pddl import Atom, Literal, parse_task

bt: Any = pytest.importorskip("behaviortreepy")



def _lamps_plan() -> StructuredPlan:
    return structured_plan(parse_task(LAMPS_DOMAIN, LAMPS_PROBLEM), LAMPS_PLAN)


def _blocks_plan() -> StructuredPlan:
    suite = next((s for s in SUITES if s.name == "blocksworld"), None)
    if suite is None:
        pytest.skip("the shared benchmark suites are not here")
    found = solved(suite, "p03")
    assert found is not None
    return structured_plan(*found)


def _without_ports(xml: str) -> str:
    root = ET.fromstring(xml)
    tree = root.find("BehaviorTree")
    assert tree is not None
    for element in tree.iter():
        if element.tag in {"Action", "Condition"}:
            for key in [k for k in element.attrib if k not in {"ID", "name"}]:
                del element.attrib[key]
    return ET.tostring(root, encoding="unicode")


class _Stubs:
    """Stub nodes for every action and condition a plan uses; conditions answer from the plan's
    own states (the state before the step being checked), actions record their step."""

    def __init__(self, plan: StructuredPlan) -> None:
        self.plan = plan
        self.ticks: list[str] = []
        self.factory = bt.BehaviorTreeFactory()
        for action in {s.action for s in plan.steps}:
            self.factory.register_simple_action(action, self._act)
        predicates = {c.atom.predicate for s in plan.steps for c in s.preconditions
                      if isinstance(c, Literal)}
        for predicate in predicates:
            self.factory.register_simple_condition(CONDITION_PREFIX + predicate, self._check)
        self.factory.register_simple_condition(COMPOUND_CONDITION_ID, self._check)

    def _act(self, node: Any) -> Any:
        self.ticks.append(node.name())
        return bt.NodeStatus.SUCCESS

    def _check(self, node: Any) -> Any:
        text = node.name()
        self.ticks.append(text)
        done = sum(1 for t in self.ticks if t.startswith("step "))
        (condition,) = split_precondition(text)
        if isinstance(condition, CompoundCondition):
            return bt.NodeStatus.SUCCESS  # the validator decided it; here only its place counts
        holds = condition.atom in self.plan.state_at(done)
        return bt.NodeStatus.SUCCESS if holds else bt.NodeStatus.FAILURE

    def tick(self, xml: str) -> Any:
        return self.factory.create_tree_from_text(xml).tick_while_running()


def _expected_ticks(plan: StructuredPlan, checks: bool) -> list[str]:
    ticks: list[str] = []
    for step in plan.steps:
        if checks:
            for c in step.preconditions:
                if isinstance(c, CompoundCondition):
                    ticks.append(c.pddl)
                elif c.atom.predicate != "=":
                    ticks.append(str(c.atom))
        ticks.append(f"step {step.number}")
    return ticks


@pytest.mark.parametrize("checks", [False, True])
@pytest.mark.parametrize("which", ["lamps", "blocksworld"])
def test_the_tree_loads_and_ticks_to_success_in_behaviortree_cpp(which: str, checks: bool) -> None:
    plan = _lamps_plan() if which == "lamps" else _blocks_plan()
    xml = to_behavior_tree(plan, checks=checks)
    check_tree_conventions(xml, plan, checks=checks)
    stubs = _Stubs(plan)
    with pytest.raises(RuntimeError, match=re.escape("but not in the providedPorts() of its")):
        stubs.tick(xml)  # the binding's registration has no ports (see the module's doc)
    assert stubs.tick(_without_ports(xml)) == bt.NodeStatus.SUCCESS
    assert stubs.ticks == _expected_ticks(plan, checks)


def test_a_false_check_stops_the_tree_before_its_action() -> None:
    plan = _lamps_plan()
    first = plan.steps[0]
    # The checks answer from the states: pretend lamp a is broken before step 1.
    broken = frozenset({Atom("broken", ("a",)), *plan.state_at(0)})
    lying = StructuredPlan(
        plan.domain, plan.problem, tuple(sorted(broken, key=str)), plan.steps, plan.cost,
        plan.unit_cost, plan.predicate_parameters,
        states=(frozenset((a.predicate, *a.args) for a in broken), *plan.states[1:]))
    stubs = _Stubs(lying)
    assert first.preconditions == (Literal(Atom("broken", ("a",)), negated=True),)
    assert stubs.tick(_without_ports(to_behavior_tree(lying, checks=True))) == bt.NodeStatus.FAILURE
    assert stubs.ticks == ["(broken a)"]
