"""The structured plan as a BehaviorTree.CPP v4 tree (XML), for a robot executive to tick.

The tree is one ``Sequence`` of the plan's steps: each step an ``<Action ID="unstack" ob="b3"
underob="b1"/>`` (node ID = the PDDL action, one input port per parameter, the step's objects as
the values). With ``checks=True`` each step becomes a ``Sequence`` of one ``Condition`` per
precondition literal, then the action, so the robot checks what the step needs before doing it:
``<Condition ID="Holds_clear" name="(clear b1)" x="b1"/>`` (the instance name is the literal, for
people and logs), a negated literal inside an ``Inverter``, and an
``or``/``forall``/``exists`` part as ``<Condition ID="PddlCondition" pddl="(or ...)"/>``.
Condition IDs carry the ``Holds_`` prefix because a domain may name an action and a predicate
alike (floortile's ``up``), and one ID cannot be both kinds; PDDL names are lower-case, so the
prefix never meets an action. Equality literals are left out: they hold by the objects alone.
A ``TreeNodesModel`` declares every node used with its ports, as Groot2 and the factory expect.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from app.planning.export.preconditions import CompoundCondition, Condition
from app.planning.export.structured import StructuredPlan, StructuredStep
from app.planning.model.errors import PlanningError

TREE_ID = "Plan"
CONDITION_PREFIX = "Holds_"
COMPOUND_CONDITION_ID = "PddlCondition"
COMPOUND_PORT = "pddl"

# BehaviorTree.CPP's IsAllowedPortName: a letter first, and not an attribute it reserves.
_PORT = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
_RESERVED_PORTS = frozenset({"name", "ID"})


class BehaviorTreeExportError(PlanningError):
    """A plan cannot be written as a tree BehaviorTree.CPP reads as meant."""

    code = "behavior_tree_export_error"


def port_names(variables: Sequence[str]) -> tuple[str, ...]:
    """Return the input port for each PDDL variable: its name without the ``?``, or ``argN`` (its
    1-based position) where that is no port name BehaviorTree.CPP accepts; unique within a node."""
    ports: list[str] = []
    for position, variable in enumerate(variables, start=1):
        port = variable.lstrip("?")
        if not _PORT.fullmatch(port) or port in _RESERVED_PORTS:
            port = f"arg{position}"
        while port in ports:
            port += "_"
        ports.append(port)
    return tuple(ports)


def _value(text: str) -> str:
    # BehaviorTree.CPP reads "{key}" as a blackboard entry, not text; it has no escape for it.
    if len(text) >= 3 and text.startswith("{") and text.endswith("}"):
        raise BehaviorTreeExportError(
            f"the object name {text!r} would be read by BehaviorTree.CPP as a blackboard entry"
        )
    return text


class _Model:
    """The node kinds a tree uses, with their ports; written actions first, each kind by ID."""

    def __init__(self) -> None:
        self.nodes: dict[tuple[str, str], tuple[tuple[str, str], ...]] = {}

    def declare(self, kind: str, node_id: str, ports: tuple[tuple[str, str], ...]) -> None:
        self.nodes.setdefault((kind, node_id), ports)

    def element(self) -> ET.Element:
        model = ET.Element("TreeNodesModel")
        for (kind, node_id), ports in sorted(self.nodes.items()):
            node = ET.SubElement(model, kind, {"ID": node_id})
            for port, description in ports:
                declared = ET.SubElement(node, "input_port", {"name": port, "type": "std::string"})
                declared.text = description
        return model


def _action(parent: ET.Element, step: StructuredStep, model: _Model) -> None:
    ports = port_names([a.parameter for a in step.arguments])
    attributes = {"ID": step.action, "name": f"step {step.number}"}
    attributes.update((p, _value(a.value)) for p, a in zip(ports, step.arguments, strict=True))
    ET.SubElement(parent, "Action", attributes)
    model.declare("Action", step.action, tuple(
        (p, f"{a.parameter} - {' or '.join(a.parameter_types)}")
        for p, a in zip(ports, step.arguments, strict=True)
    ))


def _check(parent: ET.Element, condition: Condition, plan: StructuredPlan, model: _Model) -> None:
    if isinstance(condition, CompoundCondition):
        attributes = {"ID": COMPOUND_CONDITION_ID, "name": condition.pddl, COMPOUND_PORT: condition.pddl}
        ET.SubElement(parent, "Condition", attributes)
        model.declare("Condition", COMPOUND_CONDITION_ID,
                      ((COMPOUND_PORT, "a ground PDDL condition that must hold"),))
        return
    atom = condition.atom
    if atom.predicate == "=":
        return
    variables = plan.predicate_parameters.get(atom.predicate, ())
    if len(variables) != len(atom.args):  # not declared as used: name the ports by position
        variables = tuple(f"?arg{i}" for i in range(1, len(atom.args) + 1))
    ports = port_names(variables)
    node_id = CONDITION_PREFIX + atom.predicate
    if condition.negated:
        parent = ET.SubElement(parent, "Inverter", {"name": str(condition)})
    attributes = {"ID": node_id, "name": str(atom)}
    attributes.update((p, _value(v)) for p, v in zip(ports, atom.args, strict=True))
    ET.SubElement(parent, "Condition", attributes)
    model.declare("Condition", node_id, tuple(
        (p, f"{v} of ({atom.predicate} {' '.join(variables)})")
        for p, v in zip(ports, variables, strict=True)
    ))


def to_behavior_tree(plan: StructuredPlan, checks: bool = False) -> str:
    """Return the plan as BehaviorTree.CPP v4 XML (``BTCPP_format="4"``, main tree ``Plan``).

    Raises ``BehaviorTreeExportError`` for an object named like a blackboard entry (``{x}``).
    """
    root = ET.Element("root", {"BTCPP_format": "4", "main_tree_to_execute": TREE_ID})
    tree = ET.SubElement(root, "BehaviorTree", {"ID": TREE_ID})
    sequence = ET.SubElement(tree, "Sequence", {"name": "plan"})
    model = _Model()
    for step in plan.steps:
        parent = sequence
        if checks:
            parent = ET.SubElement(sequence, "Sequence", {"name": f"check and do step {step.number}"})
            for condition in step.preconditions:
                _check(parent, condition, plan, model)
        _action(parent, step, model)
    if not plan.steps:  # a Sequence needs a child; the empty plan succeeds at once
        ET.SubElement(sequence, "AlwaysSuccess", {"name": "goal already holds"})
    root.append(model.element())
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
