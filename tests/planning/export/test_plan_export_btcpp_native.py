"""The behaviour-tree export in a native BehaviorTree.CPP v4 build, with the ports registered.

behaviortreepy cannot register ports (test_plan_export_btcpp), so this closes the gap where a
BehaviorTree.CPP install is at hand: ``DUPLEX_TEST_BTCPP_PREFIX`` names its prefix (``include/``,
``lib/``; e.g. BehaviorTree.CPP from the behaviortreepy sdist, built with cmake and installed).
``btcpp_harness.cpp`` registers a stub node for every action and condition with its input ports,
loads our XML unchanged, ticks it, and prints each tick with the port values it read; the
conditions answer from the plan's states.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from plan_export_support import LAMPS_DOMAIN, LAMPS_PLAN, LAMPS_PROBLEM, SUITES, solved

from app.planning.export import (
    CompoundCondition,
    StructuredPlan,
    port_names,
    structured_plan,
    to_behavior_tree,
)
from app.planning.export.behavior_tree import COMPOUND_CONDITION_ID, COMPOUND_PORT, CONDITION_PREFIX
from app.planning.model.pddl import parse_task

PREFIX = os.environ.get("DUPLEX_TEST_BTCPP_PREFIX")
pytestmark = pytest.mark.skipif(
    not PREFIX, reason="DUPLEX_TEST_BTCPP_PREFIX (a BehaviorTree.CPP v4 install) is not set")
HARNESS_SOURCE = Path(__file__).with_name("btcpp_harness.cpp")


@pytest.fixture(scope="module")
def harness(tmp_path_factory: pytest.TempPathFactory) -> Path:
    assert PREFIX
    binary = tmp_path_factory.mktemp("btcpp") / "harness"
    lib = Path(PREFIX) / "lib"
    subprocess.run(
        ["g++", "-std=c++17", "-O1", str(HARNESS_SOURCE), f"-I{Path(PREFIX) / 'include'}",
         f"-L{lib}", "-lbehaviortree_cpp", f"-Wl,-rpath,{lib}", "-o", str(binary)],
        check=True, timeout=300)
    return binary


def _nodes_and_ticks(sp: StructuredPlan, checks: bool) -> tuple[str, list[str]]:
    """The registrations (kind, ID, ports) and the ticks the harness must print, from the plan."""
    nodes: dict[tuple[str, str], tuple[str, ...]] = {}
    ticks: list[str] = []
    for step in sp.steps:
        for c in step.preconditions if checks else ():
            if isinstance(c, CompoundCondition):
                nodes[("Condition", COMPOUND_CONDITION_ID)] = (COMPOUND_PORT,)
                ticks.append(f"condition {COMPOUND_CONDITION_ID} {COMPOUND_PORT}={c.pddl}")
            elif c.atom.predicate != "=":
                ports = port_names(sp.predicate_parameters[c.atom.predicate])
                node_id = CONDITION_PREFIX + c.atom.predicate
                nodes[("Condition", node_id)] = ports
                values = "".join(f" {p}={v}" for p, v in zip(ports, c.atom.args, strict=True))
                ticks.append(f"condition {node_id}{values}")
        ports = port_names([a.parameter for a in step.arguments])
        nodes[("Action", step.action)] = ports
        values = "".join(f" {p}={a.value}" for p, a in zip(ports, step.arguments, strict=True))
        ticks.append(f"action {step.action} [step {step.number}]{values}")
    lines = "".join(f"{kind} {node_id} {' '.join(ports)}\n" for (kind, node_id), ports in nodes.items())
    return lines, ticks


def _run(harness: Path, sp: StructuredPlan, checks: bool, work: Path) -> None:
    nodes, ticks = _nodes_and_ticks(sp, checks)
    (work / "tree.xml").write_text(to_behavior_tree(sp, checks=checks))
    (work / "nodes.txt").write_text(nodes)
    (work / "states.txt").write_text("".join(
        ";".join(" ".join(fact) for fact in sorted(state)) + "\n" for state in sp.states))
    out = subprocess.run([str(harness), *(str(work / f) for f in ("tree.xml", "nodes.txt",
                                                                   "states.txt"))],
                         capture_output=True, text=True, timeout=60)
    assert out.stdout.splitlines() == [*ticks, "status SUCCESS"], out.stdout + out.stderr
    assert out.returncode == 0


def _plans() -> list[tuple[str, StructuredPlan]]:
    plans = [("lamps", structured_plan(parse_task(LAMPS_DOMAIN, LAMPS_PROBLEM), LAMPS_PLAN))]
    for suite in SUITES:
        found = None if suite.name == "floortile" else solved(suite, "p03")
        if found is not None:
            plans.append((suite.name, structured_plan(*found)))
    return plans


@pytest.mark.parametrize("checks", [False, True])
def test_the_tree_ticks_in_native_behaviortree_cpp_with_its_ports(
    harness: Path, checks: bool, tmp_path: Path
) -> None:
    plans = _plans()
    assert len(plans) >= 2
    for name, sp in plans:
        work = tmp_path / name
        work.mkdir()
        _run(harness, sp, checks, work)
