"""The household domains (pc, dining, cleaning, office) and the scene-graph converter.

Our PDDL is written from scratch; these tests hold it to DELTA's vocabulary (names, arities,
argument types), check that DELTA's ground truths load against it once their ``(:domain)`` is
renamed, and that the scene graph of each task, converted by ``app.planning.observe.scene_graph`` with
the domain's own ``scene_graph`` spec and joined with the ground truth's goal, solves with the
domain's planner config at DELTA's optimal cost, by a plan that is valid on DELTA's own domain
and ground-truth problem.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from app.planning.domains.spec import DomainSpec, load_domain_dir
from app.planning.downward.configs import get_config
from app.planning.downward.solve import Outcome, SolverLimits, solve
from app.planning.mapper import to_problem_pddl
from app.planning.model.extraction import Extraction, Fact
from app.planning.model.pddl import ParsedTask, parse_domain, parse_task, rename_problem_domain
from app.planning.observe.scene_graph import (
    SceneGraphError,
    is_scene_graph,
    parse_spec,
    scene_graph_facts,
    spec_predicates,
)
from app.planning.validate.validator import validate_texts

ROOT = Path(__file__).resolve().parents[2]
DELTA = ROOT.parent / "shared" / "bench" / "delta"
# our domain id -> DELTA's suite folder
SUITES = {"pc": "pc", "dining": "dining", "cleaning": "clean", "office": "office"}
PROBLEMS = ("p01", "p02")
CASES = [(domain, problem) for domain in SUITES for problem in PROBLEMS]
SOLVE_LIMIT_S = 60.0

pytestmark = pytest.mark.skipif(not DELTA.is_dir(), reason="benchmark data not present")


def _ours(domain: str) -> DomainSpec:
    return load_domain_dir(ROOT / "domains" / domain)


def _suite(domain: str) -> Path:
    return DELTA / SUITES[domain]


def _graph(domain: str, problem: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(
        (_suite(domain) / f"{problem}.observation.json").read_text(encoding="utf-8")
    )
    return data


def _ground_truth(spec: DomainSpec, problem: str) -> ParsedTask:
    text = (_suite(spec.id) / f"{problem}.pddl").read_text(encoding="utf-8")
    return parse_task(spec.pddl_text, rename_problem_domain(text, spec.id))


def _graph_spec(spec: DomainSpec) -> dict[str, Any]:
    assert spec.scene_graph is not None, f"{spec.id} has no scene_graph section"
    return dict(spec.scene_graph)


# --- the domains --------------------------------------------------------------------------


@pytest.mark.parametrize("domain", list(SUITES))
def test_domain_keeps_deltas_vocabulary(domain: str) -> None:
    spec = _ours(domain)
    theirs = parse_domain((_suite(domain) / "domain.pddl").read_text(encoding="utf-8"))
    assert spec.model.name == domain
    # Names and argument types; parameter names are the glossary's to choose.
    assert {n: p.arg_types for n, p in spec.model.predicates.items()} == {
        n: p.arg_types for n, p in theirs.predicates.items()}
    assert set(spec.model.types) == set(theirs.types)
    assert {n: [t for _, t in a.parameters] for n, a in spec.model.actions.items()} == {
        n: [t for _, t in a.parameters] for n, a in theirs.actions.items()
    }
    assert get_config(spec.planner_config).optimal, "household domains are solved optimally"


def test_cleaning_is_also_known_as_clean() -> None:
    assert _ours("cleaning").aliases == ("clean",)


@pytest.mark.parametrize("domain", list(SUITES))
def test_scene_graph_spec_names_only_domain_predicates(domain: str) -> None:
    spec = _ours(domain)
    checked = parse_spec(_graph_spec(spec))
    for predicate, arity in spec_predicates(checked).items():
        assert predicate in spec.model.predicates, predicate
        assert spec.model.predicates[predicate].arity == arity, predicate
    for type_ in (checked.room_type, checked.agent_type, checked.item_type):
        assert type_ in spec.model.types


# --- ground truth against our domain, and the converted scene graph -------------------------


@pytest.mark.parametrize(("domain", "problem"), CASES)
def test_scene_graph_with_ground_truth_goal_solves_at_deltas_cost(
    domain: str, problem: str
) -> None:
    spec = _ours(domain)
    truth = _ground_truth(spec, problem)
    assert set(truth.problem.objects) and truth.problem.goal
    graph = _graph(domain, problem)
    assert is_scene_graph(graph)

    expected = Extraction.from_problem(truth.problem)
    goal_names = {arg for fact in expected.goal for arg in fact.args}
    full = scene_graph_facts(_graph_spec(spec), graph)
    pruned = scene_graph_facts(_graph_spec(spec), graph, relevant=goal_names)
    # the converter states everything the ground truth's initial state does
    assert set(expected.init) <= set(pruned.init) <= set(full.init)
    assert {o.name for o in pruned.objects} < {o.name for o in full.objects}

    # the goal's own objects that no graph shows (my_pc) come from the goal's extraction
    shown = {o.name for o in pruned.objects}
    goal_objects = tuple(
        o for o in expected.objects if o.name in goal_names and o.name not in shown
    )
    task = Extraction(objects=pruned.objects + goal_objects, init=pruned.init, goal=expected.goal)
    result = solve(
        spec.pddl_text, to_problem_pddl(spec.model, task), config=spec.planner_config,
        limits=SolverLimits(time_limit_s=SOLVE_LIMIT_S),
    )
    assert result.outcome is Outcome.SOLVED, result.message
    meta = json.loads((_suite(domain) / f"{problem}.meta.json").read_text(encoding="utf-8"))
    assert result.cost == len(result.plan) == meta["gt_cost"]

    theirs = _suite(domain)
    verdict = validate_texts(
        (theirs / "domain.pddl").read_text(encoding="utf-8"),
        (theirs / f"{problem}.pddl").read_text(encoding="utf-8"),
        list(result.plan),
    )
    assert verdict.valid, verdict.reason


# --- the converter on small graphs ------------------------------------------------------------


def _office_graph() -> dict[str, Any]:
    return {
        "name": "tiny",
        "rooms": {
            "Study": {
                "items": {
                    "shelf": {
                        "accessible": True, "affordance": ["pick", "drop", "load", "unload"],
                        "state": "loaded",
                        "content": {"book": {"accessible": True, "affordance": ["pick"],
                                             "state": "free"}},
                    },
                    "lamp": {"accessible": False, "affordance": ["pick"], "state": "free"},
                    "fridge": {"accessible": True, "affordance": ["open"], "state": "closed, off"},
                },
                "neighbor": ["hall"],
            },
            "hall": {"items": {}, "neighbor": ["study", "hall"]},
        },
        "agent": {"position": "hall", "state": "hand-free"},
    }


def test_office_graph_maps_content_containers_and_case() -> None:
    extraction = scene_graph_facts(_graph_spec(_ours("office")), _office_graph())
    facts = set(extraction.init)
    assert {o.name: o.type for o in extraction.objects} == {
        "robot": "agent", "study": "room", "hall": "room",
        "shelf": "item", "book": "item", "lamp": "item", "fridge": "item",
    }
    assert {
        Fact("neighbor", ("study", "hall")), Fact("neighbor", ("hall", "study")),
        Fact("agent_at", ("robot", "hall")), Fact("item_at", ("shelf", "study")),
        Fact("item_in", ("book", "shelf")), Fact("item_loadable", ("shelf",)),
        Fact("item_pickable", ("book",)), Fact("item_pickable", ("lamp",)),
    } <= facts
    # a loaded container is not empty, is carried only as a container, and holds its content
    assert Fact("item_empty", ("shelf",)) not in facts
    assert Fact("item_pickable", ("shelf",)) not in facts
    assert Fact("item_at", ("book", "study")) not in facts
    assert Fact("item_accessible", ("lamp",)) not in facts
    assert Fact("neighbor", ("hall", "hall")) not in facts


def test_pruning_keeps_named_items_tools_and_content() -> None:
    graph = _office_graph()
    office = scene_graph_facts(_graph_spec(_ours("office")), graph, relevant=["Shelf"])
    assert {o.name for o in office.objects} == {"robot", "study", "hall", "shelf", "book"}
    graph["rooms"]["hall"]["items"]["mop"] = {
        "accessible": True, "affordance": ["pick", "mop_floor"], "state": "clean"
    }
    cleaning = scene_graph_facts(_graph_spec(_ours("cleaning")), graph, relevant=["lamp"])
    assert {o.name for o in cleaning.objects} == {"robot", "study", "hall", "lamp", "mop"}
    assert {Fact("item_is_mop", ("mop",)), Fact("mop_clean", ("mop",)),
            Fact("battery_full", ("robot",))} <= set(cleaning.init)


def test_agent_falls_back_to_the_default_room() -> None:
    graph = _office_graph()
    graph["rooms"]["living_room"] = {"items": {}, "neighbor": []}
    graph["agent"] = {"position": "garage"}
    extraction = scene_graph_facts(_graph_spec(_ours("office")), graph)
    assert Fact("agent_at", ("robot", "living_room")) in extraction.init
    del graph["rooms"]["living_room"]
    with pytest.raises(SceneGraphError, match="garage"):
        scene_graph_facts(_graph_spec(_ours("office")), graph)


def _broken(change: str) -> dict[str, Any]:
    graph = copy.deepcopy(_office_graph())
    rooms = graph["rooms"]
    if change == "unknown neighbour":
        rooms["hall"]["neighbor"].append("cellar")
    elif change == "duplicate item":
        rooms["hall"]["items"]["LAMP"] = {"accessible": True, "affordance": [], "state": "free"}
    elif change == "item named like a room":
        rooms["hall"]["items"]["study"] = {"accessible": True, "affordance": [], "state": "free"}
    elif change == "items not a mapping":
        rooms["hall"]["items"] = ["lamp"]
    elif change == "room not a mapping":
        rooms["hall"] = "a hall"
    elif change == "state not text":
        rooms["Study"]["items"]["lamp"]["state"] = 3
    elif change == "affordance not a list":
        rooms["Study"]["items"]["lamp"]["affordance"] = "pick"
    elif change == "no rooms":
        graph["rooms"] = {}
    return graph


@pytest.mark.parametrize(
    "change",
    ["unknown neighbour", "duplicate item", "item named like a room", "items not a mapping",
     "room not a mapping", "state not text", "affordance not a list", "no rooms"],
)
def test_malformed_graph_raises(change: str) -> None:
    with pytest.raises(SceneGraphError):
        scene_graph_facts(_graph_spec(_ours("office")), _broken(change))


@pytest.mark.parametrize(
    "observation",
    [None, "The robot is in the kitchen.", ["kitchen"], {"objects": [], "init": [], "goal": []},
     {"rooms": ["kitchen"]}],
)
def test_other_observations_are_not_scene_graphs(observation: Any) -> None:
    assert not is_scene_graph(observation)


@pytest.mark.parametrize("graph", [{"objects": [], "init": []}, {"rooms": ["kitchen"]}])
def test_converting_what_is_not_a_scene_graph_raises(graph: dict[str, Any]) -> None:
    with pytest.raises(SceneGraphError, match="not a scene graph"):
        scene_graph_facts(_graph_spec(_ours("office")), graph)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.pop("rooms"), "scene_graph.rooms"),
        (lambda s: s["items"]["facts"].append({"predicate": "p", "colour": "red"}), "colour"),
        (lambda s: s["items"]["facts"].append({"predicate": "p", "name": "("}), "regex"),
        (lambda s: s["agent"].update(name=""), "agent.name"),
    ],
)
def test_malformed_spec_raises(edit: Any, message: str) -> None:
    spec = copy.deepcopy(_graph_spec(_ours("office")))
    edit(spec)
    with pytest.raises(SceneGraphError, match=message):
        scene_graph_facts(spec, _office_graph())
