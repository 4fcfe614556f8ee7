"""The offline rule-based extractor on the shared tasks, on tasks it has never seen, and alone.

Success on a shared task is the strongest check there is: the extracted objects, initial facts
and goal facts equal the ground truth's. The one allowance is an object the text only counts and
never names ("There are 2 rooms" where room2 is mentioned nowhere): the extractor must not invent
it, and it is harmless, as no fact of the ground truth mentions it. (Where a text names no object
of a counted kind at all and the domain's worked example shows how such objects are named, as in
tyreworld, the extractor names them that way.)
"""

from __future__ import annotations

import itertools
import random
from dataclasses import replace
from pathlib import Path

import pytest

from app.planning.domains.spec import DomainSpec, load_domain, load_domain_dir
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.pddl import parse_task, rename_problem_domain
from app.planning.rules import SENTENCE_ACCOUNT
from app.planning.rules.extractor import RulesResult, extract_with_rules

ROOT = Path(__file__).resolve().parents[3]
BENCH = ROOT.parent / "shared" / "bench"
SUITES = {
    "blocksworld": BENCH / "llmp" / "blocksworld",
    "grippers": BENCH / "llmp" / "grippers",
    "visitall": BENCH / "visitall",
    "tyreworld": BENCH / "llmp" / "tyreworld",
}
# Ground truths that re-declare domain constants have a copy without them (bench README).
_TRUTHS = {"tyreworld": "gt_without_constants"}
TARGET_RATE = 0.9


def _spec(domain: str) -> DomainSpec:
    return load_domain_dir(ROOT / "domains" / domain)


def _sets(e: Extraction) -> tuple[set[ObjectDecl], set[Fact], set[Fact]]:
    return set(e.objects), set(e.init), set(e.goal)


def _ground_truth(spec: DomainSpec, path: Path) -> Extraction:
    text = rename_problem_domain(path.read_text(encoding="utf-8"), spec.id)
    return Extraction.from_problem(parse_task(spec.pddl_text, text).problem)


def _matches_truth(got: Extraction, truth: Extraction) -> bool:
    objects, init, goal = _sets(got)
    true_objects, true_init, true_goal = _sets(truth)
    if init != true_init or goal != true_goal or not objects <= true_objects:
        return False
    mentioned = {a for f in (*truth.init, *truth.goal) for a in f.args}
    return all(o.name not in mentioned for o in true_objects - objects)


def _warnings(result: RulesResult) -> list[str]:
    return [d.code for d in result.diagnostics if d.severity is not Severity.INFO]


@pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")
@pytest.mark.parametrize("domain", sorted(SUITES))
def test_shared_tasks_match_the_ground_truth(domain: str) -> None:
    spec = _spec(domain)
    outcome: dict[str, bool] = {}
    for nl in sorted(SUITES[domain].glob("p[0-9][0-9].nl")):
        result = extract_with_rules(spec, nl.read_text(encoding="utf-8"))
        truth = _ground_truth(spec, nl.parent / _TRUTHS.get(domain, ".") / f"{nl.stem}.pddl")
        outcome[nl.stem] = _matches_truth(result.extraction, truth)
    assert len(outcome) == 10
    rate = sum(outcome.values()) / len(outcome)
    assert rate >= TARGET_RATE, f"{domain}: {rate:.0%} matched; per task {outcome}"


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_worked_example_reads_back(domain: str) -> None:
    spec = _spec(domain)
    result = extract_with_rules(spec, spec.example_task)
    assert _sets(result.extraction) == _sets(spec.example_extraction)
    assert _warnings(result) == []


# --- tasks worded like the benchmark's, with other names and sizes -----------------------------

COLOURS = ["red", "blue", "green", "yellow", "purple", "orange", "white", "black", "pink"]


def _blocks_task(rng: random.Random, names: list[str]) -> tuple[str, Extraction]:
    def towers() -> list[list[str]]:
        order = names[:]
        rng.shuffle(order)
        result: list[list[str]] = []
        for name in order:
            if result and rng.random() < 0.6:
                result[-1].append(name)
            else:
                result.append([name])
        return result

    lines = [f"You have {len(names)} blocks."]
    init: list[Fact] = [Fact("arm-empty")]
    for tower in towers():
        lines.append(f"{tower[0]} is on the table.")
        init.append(Fact("on-table", (tower[0],)))
        for below, top in itertools.pairwise(tower):
            lines.append(f"{top} is on top of {below}.")
            init.append(Fact("on", (top, below)))
        lines.append(f"{tower[-1]} is clear.")
        init.append(Fact("clear", (tower[-1],)))
    lines += ["Your arm is empty.", "Your goal is to move the blocks."]
    goal: list[Fact] = []
    for tower in towers():
        for below, top in itertools.pairwise(tower):
            lines.append(f"{top} should be on top of {below}.")
            goal.append(Fact("on", (top, below)))
    objects = tuple(ObjectDecl(n, "object") for n in names)
    return "\n".join(lines), Extraction(objects, tuple(init), tuple(goal))


def test_five_block_tower_with_colour_names() -> None:
    text = (
        "You have 5 blocks. red is on top of blue. blue is on top of green. "
        "green is on top of yellow. yellow is on top of purple. purple is on the table. "
        "red is clear. Your arm is empty. Your goal is to move the blocks. "
        "purple should be on top of red."
    )
    result = extract_with_rules(_spec("blocksworld"), text)
    assert result.extraction.to_json() == {
        "objects": [{"name": n, "type": "object"}
                    for n in ("red", "blue", "green", "yellow", "purple")],
        "init": [
            {"predicate": "on", "args": ["red", "blue"]},
            {"predicate": "on", "args": ["blue", "green"]},
            {"predicate": "on", "args": ["green", "yellow"]},
            {"predicate": "on", "args": ["yellow", "purple"]},
            {"predicate": "on-table", "args": ["purple"]},
            {"predicate": "clear", "args": ["red"]},
            {"predicate": "arm-empty", "args": []},
        ],
        "goal": [{"predicate": "on", "args": ["purple", "red"]}],
    }
    assert _warnings(result) == []


@pytest.mark.parametrize("seed", range(6))
def test_unseen_blocksworld_tasks(seed: int) -> None:
    rng = random.Random(seed)
    names = rng.sample(COLOURS, rng.randint(2, len(COLOURS)))
    text, expected = _blocks_task(rng, names)
    result = extract_with_rules(_spec("blocksworld"), text)
    assert _sets(result.extraction) == _sets(expected)
    assert _warnings(result) == []


ROOMS = ["kitchen", "hall", "lab", "office", "garage", "attic"]
THINGS = ["apple", "lemon", "cherry", "plum", "melon", "kiwi", "mango"]


@pytest.mark.parametrize("seed", range(5))
def test_unseen_grippers_tasks(seed: int) -> None:
    rng = random.Random(seed)
    robots = [f"robot{n}" for n in sorted(rng.sample(range(1, 10), rng.randint(1, 3)))]
    rooms = rng.sample(ROOMS, rng.randint(2, len(ROOMS)))
    things = rng.sample(THINGS, rng.randint(1, len(THINGS)))
    where = {r: rooms[i % len(rooms)] for i, r in enumerate(robots)}
    lying = {t: rooms[(i + 1) % len(rooms)] for i, t in enumerate(things)}
    target = {t: rng.choice(rooms) for t in things}
    lines = [
        f"You control {len(robots)} robots, each robot has a left gripper and a right gripper.",
        f"There are {len(rooms)} rooms and {len(things)} balls.",
        " ".join(f"{r} is in {where[r]}." for r in robots),
        " ".join(f"{t} is in {lying[t]}." for t in things),
        "The robots' grippers are free.",
        "Your goal is to transport the balls to their destinations.",
        *(f"{t} should be in {target[t]}." for t in things),
    ]
    # Every room appears in some fact: a counted room that no sentence names is not invented.
    unused = [r for r in rooms if r not in where.values() and r not in lying.values()]
    lines += [f"{things[0]} should be in {room}." for room in unused]
    goal = [Fact("at", (t, target[t])) for t in things]
    goal += [Fact("at", (things[0], room)) for room in unused]
    grippers = {r: (f"lgripper{r[5:]}", f"rgripper{r[5:]}") for r in robots}
    expected_objects = {ObjectDecl(r, "robot") for r in robots}
    expected_objects |= {ObjectDecl(g, "gripper") for pair in grippers.values() for g in pair}
    expected_objects |= {ObjectDecl(r, "room") for r in rooms}
    expected_objects |= {ObjectDecl(t, "object") for t in things}
    init = {Fact("at-robby", (r, where[r])) for r in robots}
    init |= {Fact("at", (t, lying[t])) for t in things}
    init |= {Fact("free", (r, g)) for r in robots for g in grippers[r]}
    result = extract_with_rules(_spec("grippers"), "\n".join(lines))
    assert _sets(result.extraction) == (expected_objects, init, set(goal))
    assert _warnings(result) == []


@pytest.mark.parametrize(("width", "height"), [(2, 2), (3, 2), (4, 3)])
def test_unseen_visitall_grids(width: int, height: int) -> None:
    cells = [f"x{x}y{y}" for y in range(height) for x in range(width)]
    edges = [(f"x{x}y{y}", f"x{x + 1}y{y}") for y in range(height) for x in range(width - 1)]
    edges += [(f"x{x}y{y}", f"x{x}y{y + 1}") for y in range(height - 1) for x in range(width)]
    wanted = cells[1::2]
    lines = [
        f"There are {len(cells)} places: {', '.join(cells)}.",
        *(f"{a} and {b} are connected." for a, b in edges),
        f"The robot is at {cells[0]}.",
        f"{cells[0]} has been visited.",
        "Your goal is to visit places.",
        f"{', '.join(wanted[:-1])} and {wanted[-1]} should be visited."
        if len(wanted) > 1 else f"{wanted[0]} should be visited.",
    ]
    result = extract_with_rules(_spec("visitall"), "\n".join(lines))
    objects, init, goal = _sets(result.extraction)
    assert objects == {ObjectDecl(c, "place") for c in cells}
    assert init == {Fact("connected", (a, b)) for a, b in edges} | {
        Fact("connected", (b, a)) for a, b in edges
    } | {Fact("at-robot", (cells[0],)), Fact("visited", (cells[0],))}
    assert goal == {Fact("visited", (c,)) for c in wanted}
    assert _warnings(result) == []


# --- wording the rules handle generically ------------------------------------------------------

def test_lists_negations_semicolons_and_cues() -> None:
    text = (
        "red and blue are on the table; green is on top of red\n"
        "blue is clear; green is clear. The arm is empty.\n"
        "Goal: blue should be on top of green, and red must not be on the table. "
        "green needs to be clear"
    )
    result = extract_with_rules(_spec("blocksworld"), text)
    assert set(result.extraction.init) == {
        Fact("on-table", ("red",)), Fact("on-table", ("blue",)), Fact("on", ("green", "red")),
        Fact("clear", ("blue",)), Fact("clear", ("green",)), Fact("arm-empty"),
    }
    assert set(result.extraction.goal) == {
        Fact("on", ("blue", "green")), Fact("on-table", ("red",), negated=True),
        Fact("clear", ("green",)),
    }


def test_obligation_wording_is_a_goal_even_before_a_cue() -> None:
    text = "b2 should be on top of b1. b1 is on the table. b2 is on the table. The arm is empty."
    result = extract_with_rules(_spec("blocksworld"), text)
    assert result.extraction.goal == (Fact("on", ("b2", "b1")),)
    assert Fact("on-table", ("b2",)) in result.extraction.init


def test_declared_names_and_types() -> None:
    text = (
        "There are 3 rooms: den, bath and porch. You control 1 robot. r2d2 is a robot. "
        "r2d2 is in den. ball7 is in porch. Your goal is that ball7 is in bath."
    )
    result = extract_with_rules(_spec("grippers"), text)
    objects = {o.name: o.type for o in result.extraction.objects}
    assert objects == {"den": "room", "bath": "room", "porch": "room", "r2d2": "robot",
                       "ball7": "object"}
    assert set(result.extraction.init) == {Fact("at-robby", ("r2d2", "den")),
                                           Fact("at", ("ball7", "porch"))}
    assert result.extraction.goal == (Fact("at", ("ball7", "bath")),)


def test_unplaced_sentences_are_reported_not_guessed() -> None:
    text = (
        "You have 2 blocks. b1 is on the table. The weather is lovely today. b2 is on top of b1. "
        "b2 is clear. Your arm is empty. Your goal is to move the blocks. "
        "b1 should be on top of b2. b2 wants a holiday."
    )
    result = extract_with_rules(_spec("blocksworld"), text)
    unplaced = [d for d in result.diagnostics if d.code == "unplaced_sentence"]
    assert [d.subject for d in unplaced] == [("The weather is lovely today",)]
    assert all(d.level == 1 and d.severity is Severity.WARNING for d in unplaced)
    # A goal sentence left unread is an error: the goal as read would be another task.
    unread = [d for d in result.diagnostics if d.code == "unread_goal_sentence"]
    assert [(d.subject, d.severity) for d in unread] == [
        (("b2 wants a holiday",), Severity.ERROR)]
    assert set(result.extraction.init) == {
        Fact("on-table", ("b1",)), Fact("on", ("b2", "b1")), Fact("clear", ("b2",)),
        Fact("arm-empty"),
    }
    assert result.extraction.goal == (Fact("on", ("b1", "b2")),)


def test_goal_cue_naming_objects_it_cannot_read_is_an_error() -> None:
    text = "b1 is on the table. b1 is clear. Your goal is to juggle b1."
    result = extract_with_rules(_spec("blocksworld"), text)
    assert [(d.code, d.severity) for d in result.diagnostics if d.code not in SENTENCE_ACCOUNT] == [
        ("unread_goal_sentence", Severity.ERROR)]


def test_a_cue_with_no_object_names_states_nothing_and_is_no_error() -> None:
    text = ("b1 is on the table. b2 is on the table. b1 is clear. b2 is clear. The arm is empty. "
            "Your goal is to move the blocks. b1 should be on top of b2.")
    result = extract_with_rules(_spec("blocksworld"), text)
    assert not [d for d in result.diagnostics if d.severity is Severity.ERROR]
    assert result.extraction.goal == (Fact("on", ("b1", "b2")),)


def test_counted_but_unnamed_objects_are_not_invented() -> None:
    text = (
        "You control 1 robot, each robot has a left gripper and a right gripper. "
        "There are 3 rooms. robot1 is in hall. ball1 is in room3. "
        "Your goal is that ball1 is in hall."
    )
    result = extract_with_rules(_spec("grippers"), text)
    names = [o.name for o in result.extraction.objects]
    # hall is not of the series room1, room2, room3 (tests/planning/rules/test_rules_series.py has
    # counts completed from their series).
    assert "room1" not in names and "room2" not in names
    mismatch = [d for d in result.diagnostics if d.code == "count_mismatch"]
    assert len(mismatch) == 1 and "3 rooms" in mismatch[0].message


def test_parts_are_unnamed_without_an_example_that_names_them() -> None:
    spec = _spec("grippers")
    bare = replace(spec, example_task="robot1 is in room1.", example_extraction=Extraction())
    text = "You control 1 robot, each robot has a left gripper and a right gripper. robot1 is in r."
    result = extract_with_rules(bare, text)
    unnamed = [d for d in result.diagnostics if d.code == "unnamed_parts"]
    assert len(unnamed) == 2
    assert all(o.type != "gripper" for o in result.extraction.objects)


def test_deterministic() -> None:
    spec = _spec("grippers")
    text = (SUITES["grippers"] / "p05.nl").read_text(encoding="utf-8") if BENCH.is_dir() else (
        spec.example_task
    )
    first = extract_with_rules(spec, text)
    for _ in range(3):
        again = extract_with_rules(spec, text)
        assert again.extraction.to_json() == first.extraction.to_json()
        assert again.diagnostics == first.diagnostics
    # The order of the initial sentences changes the order of the output, not its content.
    lines = text.splitlines()
    shuffled = "\n".join([lines[0], lines[1], lines[3], lines[2], *lines[4:]])
    assert _sets(extract_with_rules(spec, shuffled).extraction) == _sets(first.extraction)


# --- a domain registered later, with a glossary written the same way ---------------------------

LAMPS_PDDL = """
(define (domain lamps)
  (:requirements :strips :typing)
  (:types lamp room)
  (:predicates (stands-in ?l - lamp ?r - room) (lit ?l - lamp) (dark ?r - room))
  (:action switch-on :parameters (?l - lamp ?r - room)
    :precondition (stands-in ?l ?r)
    :effect (and (lit ?l) (not (dark ?r)))))
"""
LAMPS_YAML = """
id: lamps
title: Lamps
description: Lamps stand in rooms and can be switched on.
types:
  lamp: {meaning: a lamp, nouns: [lamp, lamps]}
  room: {meaning: a room, nouns: [room, rooms]}
predicates:
  stands-in: {meaning: "{0} stands in {1}", templates: ["{0} stands in {1}"]}
  lit: {meaning: "{0} is lit", templates: ["{0} is lit", "{0} is switched on"]}
  dark: {meaning: "{0} is dark", templates: ["{0} is dark"]}
actions:
  switch-on: {meaning: switch a lamp on, template: "switch on {0} in {1}"}
example:
  task: "There is 1 lamp: l1. l1 stands in hall. hall is dark. Your goal is that l1 is lit."
  extraction:
    objects: [{name: l1, type: lamp}, {name: hall, type: room}]
    init: [{predicate: stands-in, args: [l1, hall]}, {predicate: dark, args: [hall]}]
    goal: [{predicate: lit, args: [l1]}]
"""


def test_a_new_domain_needs_only_its_glossary() -> None:
    spec = load_domain(LAMPS_PDDL, LAMPS_YAML)
    text = (
        "You have 3 lamps. lamp_1 stands in the study; lamp_2 and lamp_3 stand in the cellar. "
        "The study and the cellar are dark. The lamps should be switched on, "
        "but the cellar should not be dark."
    )
    result = extract_with_rules(spec, text)
    assert result.extraction.to_json() == {
        "objects": [
            {"name": "lamp_1", "type": "lamp"}, {"name": "study", "type": "room"},
            {"name": "lamp_2", "type": "lamp"}, {"name": "lamp_3", "type": "lamp"},
            {"name": "cellar", "type": "room"},
        ],
        "init": [
            {"predicate": "stands-in", "args": ["lamp_1", "study"]},
            {"predicate": "stands-in", "args": ["lamp_2", "cellar"]},
            {"predicate": "stands-in", "args": ["lamp_3", "cellar"]},
            {"predicate": "dark", "args": ["study"]},
            {"predicate": "dark", "args": ["cellar"]},
        ],
        "goal": [
            {"predicate": "lit", "args": ["lamp_1"]},
            {"predicate": "lit", "args": ["lamp_2"]},
            {"predicate": "lit", "args": ["lamp_3"]},
            {"predicate": "dark", "args": ["cellar"], "negated": True},
        ],
    }
    assert _warnings(result) == []


# --- goal clauses without a copula, "or" lists, group statements --------------------------------

@pytest.mark.parametrize(
    ("cue", "expected"),
    [
        ("Your goal is to have red on top of blue.", {Fact("on", ("red", "blue"))}),
        ("I want red on top of blue and green on the table.",
         {Fact("on", ("red", "blue")), Fact("on-table", ("green",))}),
        ("I'd like blue on top of green, red not on the table, and red to be clear.",
         {Fact("on", ("blue", "green")), Fact("on-table", ("red",), negated=True),
          Fact("clear", ("red",))}),
        ("We would like green clear.", {Fact("clear", ("green",))}),
    ],
)
def test_goal_clause_after_a_cue_may_leave_out_the_copula(cue: str, expected: set[Fact]) -> None:
    text = (
        "red is on the table. blue is on the table. green is on top of red. "
        f"blue is clear. green is clear. The arm is empty. {cue}"
    )
    result = extract_with_rules(_spec("blocksworld"), text)
    assert set(result.extraction.goal) == expected
    assert _warnings(result) == []


def test_a_clause_without_copula_and_without_cue_is_not_read() -> None:
    text = "red is on the table. blue on top of red. Your goal is that blue is clear."
    result = extract_with_rules(_spec("blocksworld"), text)
    assert [d.subject for d in result.diagnostics if d.code == "unplaced_sentence"] == [
        ("blue on top of red",)
    ]
    assert set(result.extraction.init) == {Fact("on-table", ("red",))}


def test_or_lists_state_each_fact_but_a_goal_choice_is_not_guessed() -> None:
    text = (
        "You have 2 robots. robot1 is at tile_0-1. robot2 is at tile_0-2. "
        "Each robot can paint in color red, green or blue. "
        "Your goal is that tile_0-1 is red or green."
    )
    result = extract_with_rules(_spec("floortile"), text)
    available = {f for f in result.extraction.init if f.predicate == "available-color"}
    assert available == {Fact("available-color", (c,)) for c in ("red", "green", "blue")}
    assert result.extraction.goal == ()
    assert [d.code for d in result.diagnostics if d.code not in SENTENCE_ACCOUNT] == [
        "unread_goal_sentence"]


def test_group_statements_and_counts_named_as_the_worked_example_does() -> None:
    # The text counts a shaker, its levels and dispensers without naming them; barman's worked
    # example names them shaker1, l0, l1, ... and dispenser1, ...: the count is named that way.
    text = (
        "You have 1 shaker with 2 levels and 2 dispensers. "
        "There are 2 shot glasses: glass_a and glass_b. "
        "The shaker and shot glasses are clean, empty, and on the table. "
        "Your left and right hands are empty."
    )
    result = extract_with_rules(_spec("barman"), text)
    vessels = ("shaker1", "glass_a", "glass_b")
    assert set(result.extraction.objects) == {
        ObjectDecl("glass_a", "shot"), ObjectDecl("glass_b", "shot"),
        ObjectDecl("left", "hand"), ObjectDecl("right", "hand"),
        ObjectDecl("shaker1", "shaker"), ObjectDecl("l0", "level"), ObjectDecl("l1", "level"),
        ObjectDecl("dispenser1", "dispenser"), ObjectDecl("dispenser2", "dispenser"),
    }
    assert set(result.extraction.init) == {
        Fact(p, (v,)) for p in ("clean", "empty", "ontable") for v in vessels
    } | {Fact("handempty", ("left",)), Fact("handempty", ("right",))} | {
        # The glossary's level chain and shaker defaults (rules/chains.py, rules/defaults.py).
        Fact("next", ("l0", "l1")), Fact("shaker-empty-level", ("shaker1", "l0")),
        Fact("shaker-level", ("shaker1", "l0")),
    }
    assert _warnings(result) == []


@pytest.mark.parametrize("hubs", [2, 3, 6])
def test_unseen_tyreworld_tasks_pair_plural_nouns_in_order(hubs: int) -> None:
    text = (
        f"There are {hubs} hubs, {hubs} nuts, {hubs} flat tyres and {hubs} intact tyres, and "
        "you have a boot. The intact tyres, the pump and the jack are in the boot. "
        "The wrench is in the boot. The boot is closed. The boot is unlocked. "
        "The nuts are tight on the hubs. The flat tyres are on the hubs. "
        "The hubs are fastened. The hubs are on the ground. "
        "I want the intact tyres on the hubs and the flat tyres in the boot."
    )
    result = extract_with_rules(_spec("tyreworld"), text)
    n = range(1, hubs + 1)
    hub = [f"the-hub{i}" for i in n]
    assert set(result.extraction.objects) == (
        {ObjectDecl(h, "hub") for h in hub} | {ObjectDecl(f"nuts{i}", "nut") for i in n}
        | {ObjectDecl(f"{w}{i}", "wheel") for w in "wr" for i in n}
        | {ObjectDecl("boot", "container")}
    )
    init = set(result.extraction.init)
    # Each nut on its own hub, not on every hub; "intact tyres" are intact, flat ones are not.
    assert {f for f in init if f.predicate == "tight"} == {
        Fact("tight", (f"nuts{i}", f"the-hub{i}")) for i in n
    }
    assert {f for f in init if f.predicate == "on"} == {
        Fact("on", (f"w{i}", f"the-hub{i}")) for i in n
    }
    assert {f for f in init if f.predicate == "intact"} == {Fact("intact", (f"r{i}",)) for i in n}
    assert {Fact("in", (t, "boot")) for t in ("jack", "pump", "wrench")} <= init
    assert set(result.extraction.goal) == {
        Fact("on", (f"r{i}", f"the-hub{i}")) for i in n
    } | {Fact("in", (f"w{i}", "boot")) for i in n}
    assert _warnings(result) == []


def test_a_modified_noun_ranges_over_the_objects_declared_under_it() -> None:
    text = (
        "Depot storeareas are: depot7-1-1, depot7-1-2. Container storeareas are: cont-0-0. "
        "All depot storeareas are in depot7. All container storeareas are in container3. "
        "crate4 is on cont-0-0. hoist2 is in depot7-1-2. Your goal is to move all crates to depot7."
    )
    result = extract_with_rules(_spec("storage"), text)
    within = {f for f in result.extraction.init if f.predicate == "in"}
    assert within == {
        Fact("in", ("depot7-1-1", "depot7")), Fact("in", ("depot7-1-2", "depot7")),
        Fact("in", ("cont-0-0", "container3")),
    }
    assert result.extraction.goal == (Fact("in", ("crate4", "depot7")),)


LAMPS_COUNTED_YAML = LAMPS_YAML.replace(
    'task: "There is 1 lamp: l1. l1 stands in hall. hall is dark. Your goal is that l1 is lit."',
    'task: "You have 2 lamps. The lamps stand in hall. hall is dark. The lamps should be lit."',
).replace(
    """    objects: [{name: l1, type: lamp}, {name: hall, type: room}]
    init: [{predicate: stands-in, args: [l1, hall]}, {predicate: dark, args: [hall]}]
    goal: [{predicate: lit, args: [l1]}]""",
    """    objects: [{name: lamp_0, type: lamp}, {name: lamp_1, type: lamp}, {name: hall, type: room}]
    init: [{predicate: stands-in, args: [lamp_0, hall]}, {predicate: stands-in, args: [lamp_1, hall]},
           {predicate: dark, args: [hall]}]
    goal: [{predicate: lit, args: [lamp_0]}, {predicate: lit, args: [lamp_1]}]""",
)


def test_counted_objects_follow_the_worked_examples_naming_with_its_offset() -> None:
    spec = load_domain(LAMPS_PDDL, LAMPS_COUNTED_YAML)
    text = "You have 3 lamps. The lamps stand in the cellar. Your goal is to have the lamps lit."
    result = extract_with_rules(spec, text)
    lamps = ("lamp_0", "lamp_1", "lamp_2")
    assert set(result.extraction.objects) == {ObjectDecl(n, "lamp") for n in lamps} | {
        ObjectDecl("cellar", "room")
    }
    assert set(result.extraction.init) == {Fact("stands-in", (n, "cellar")) for n in lamps}
    assert set(result.extraction.goal) == {Fact("lit", (n,)) for n in lamps}
    assert _warnings(result) == []
    # With names of its own the text keeps them; with the plain example, nothing is invented.
    named = extract_with_rules(spec, "You have 1 lamp. l9 is a lamp. l9 stands in hall.")
    assert [o.name for o in named.extraction.objects] == ["l9", "hall"]
    plain = extract_with_rules(load_domain(LAMPS_PDDL, LAMPS_YAML), text)
    assert not any(o.type == "lamp" for o in plain.extraction.objects)
    assert "count_mismatch" in _warnings(plain)
