"""Free wordings the rule reader reads with the glossary's templates alone, and the near misses
it must not read as facts."""

from __future__ import annotations

from pathlib import Path

from app.planning.domains.spec import load_domain_dir
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Fact
from app.planning.rules import extract_with_rules
from app.planning.rules.extractor import RulesResult
from app.planning.rules.templates import compile_templates, match_clause
from app.planning.rules.vocabulary import vocabulary

DOMAINS = Path(__file__).resolve().parents[3] / "domains"


def _read(domain: str, text: str) -> RulesResult:
    return extract_with_rules(load_domain_dir(DOMAINS / domain), text)


def _warned(result: RulesResult) -> list[str]:
    return [d.code for d in result.diagnostics if d.severity is not Severity.INFO]


def _connected(a: str, b: str) -> set[Fact]:
    return {Fact("connected", (a, b)), Fact("connected", (b, a))}


def test_and_so_are_repeats_the_first_clauses_predicate() -> None:
    result = _read("visitall", "There are 3 places: t1, t2, t3. t1 and t2 are connected, and so are "
                               "t2 and t3. The robot is at t1. Your goal is that t3 has been visited.")
    assert {f for f in result.extraction.init if f.predicate == "connected"} == (
        _connected("t1", "t2") | _connected("t2", "t3")
    )
    assert _warned(result) == []
    blocks = _read("blocksworld", "b1 is on the table, and so is b2. Your goal is that b1 is on b2.")
    assert set(blocks.extraction.init) == {Fact("on-table", ("b1",)), Fact("on-table", ("b2",))}


def test_a_participle_template_reads_its_command_in_goals_only() -> None:
    result = _read("visitall", "There are 3 places: c1, c2, c3. c1 and c2 are connected. The robot "
                               "is in c2. c2 has been visited. Visit c1 and c3.")
    assert set(result.extraction.goal) == {Fact("visited", ("c1",)), Fact("visited", ("c3",))}
    spec = load_domain_dir(DOMAINS / "visitall")
    templates = compile_templates(spec, vocabulary(spec))
    assert match_clause(templates, "visit c1") == []
    assert {m.predicate for m in match_clause(templates, "visit c1", goal=True)} == {"visited"}


def test_a_command_over_a_noun_names_nothing() -> None:
    # "Your goal is to visit places" says what kind of task it is, not which places.
    result = _read("visitall", "There are 2 places: p1, p2. p1 and p2 are connected. The robot is "
                               "at p1. Your goal is to visit places. p2 should be visited.")
    assert result.extraction.goal == (Fact("visited", ("p2",)),)


def test_a_count_with_its_names_and_facts_in_apposition() -> None:
    result = _read("blocksworld", "There are 2 blocks, b1 and b2, both on the table and both clear. "
                                  "Your hand is empty. Put b1 on b2.")
    assert {o.name for o in result.extraction.objects} == {"b1", "b2"}
    assert set(result.extraction.init) == {
        Fact(p, (b,)) for p in ("on-table", "clear") for b in ("b1", "b2")
    } | {Fact("arm-empty", ())}
    assert result.extraction.goal == (Fact("on", ("b1", "b2")),)
    assert _warned(result) == []


def test_an_apposition_with_fewer_names_than_its_count_is_not_read() -> None:
    result = _read("blocksworld", "There are 3 blocks, b1 and b2, both clear. Put b1 on b2.")
    assert not [f for f in result.extraction.init if f.predicate == "clear"]
    assert "unplaced_sentence" in _warned(result)


def test_a_property_word_is_no_object_name() -> None:
    result = _read("blocksworld", "b1 and b2 are on the table and clear. Your goal is that b1 is on b2.")
    assert set(result.extraction.init) == {
        Fact(p, (b,)) for p in ("on-table", "clear") for b in ("b1", "b2")
    }
    assert {o.name for o in result.extraction.objects} == {"b1", "b2"}


def test_when_the_facts_hold_is_dropped_only_where_the_words_do_not_read() -> None:
    result = _read("blocksworld", "b1 is on the table. b2 is on top of b1. b2 is clear, and your arm "
                                  "is empty right now. b1 should end up on top of b2 when you are done.")
    assert Fact("arm-empty", ()) in result.extraction.init
    assert result.extraction.goal == (Fact("on", ("b1", "b2")),)
    assert _warned(result) == []
    # Termes states a negated goal with "at the end" in its own template.
    termes = _read("termes", "Your goal is that the robot has no block. "
                             "You cannot have an unplaced block at the end.")
    assert Fact("has-block", (), negated=True) in termes.extraction.goal


def test_properties_after_a_noun_are_no_names_of_it() -> None:
    # "The shaker is clean, empty" once declared shakers named "clean" and "empty".
    result = _read("barman", "You have 1 shaker with 3 levels, 2 shot glasses. The shaker is "
                             "clean, empty and on the table, and so are the shot glasses. "
                             "Your left and right hands are empty. shot1 contains cocktail1.")
    names = {o.name for o in result.extraction.objects}
    assert not names & {"clean", "empty"}
    assert {Fact(p, (v,)) for p in ("clean", "empty", "ontable")
            for v in ("shaker1", "shot1", "shot2")} <= set(result.extraction.init)
    assert _warned(result) == []


GRIPPERS_HEAD = ("You control 1 robots, each robot has a left gripper and a right gripper. "
                 "There are 2 rooms and {balls} balls. robot1 is in room1. ")


def test_all_of_a_counted_noun_the_glossary_does_not_know() -> None:
    # Balls are plain objects in grippers: "all balls" are the counted balls, named as the text
    # names them, or as the worked example names its 2 balls when the text names none.
    named = _read("grippers", GRIPPERS_HEAD.format(balls=2) + "ball1 and ball2 are in room2. "
                  "The robots' grippers are free. Both balls should be in room1 when you are done.")
    assert set(named.extraction.goal) == {Fact("at", (b, "room1")) for b in ("ball1", "ball2")}
    unnamed = _read("grippers", GRIPPERS_HEAD.format(balls=2) + "All balls are in room1. "
                    "The robots' grippers are free. I need all balls in room2.")
    assert {f for f in unnamed.extraction.init if f.predicate == "at"} == {
        Fact("at", (b, "room1")) for b in ("ball1", "ball2")
    }
    assert set(unnamed.extraction.goal) == {Fact("at", (b, "room2")) for b in ("ball1", "ball2")}
    assert _warned(named) == [] and _warned(unnamed) == []


def test_all_of_an_unknown_noun_named_in_part_is_not_read() -> None:
    result = _read("grippers", GRIPPERS_HEAD.format(balls=3) + "ball1 and ball2 are in room2. "
                   "All balls should be in room1.")
    assert result.extraction.goal == ()
    assert "unread_goal_sentence" in _warned(result)


def test_a_pronoun_that_can_only_mean_the_names_before_it() -> None:
    result = _read("blocksworld", "I have 3 blocks: a1, a2 and a3. a1, a2 and a3 are on the table. "
                                  "All of them are clear and the arm is empty. I want a1 on top of a2.")
    assert {f for f in result.extraction.init if f.predicate == "clear"} == {
        Fact("clear", (b,)) for b in ("a1", "a2", "a3")
    }
    assert _warned(result) == []


def test_a_pronoun_that_could_mean_more_is_not_read() -> None:
    # "They" after "b1 and b2 are on b3" could mean b1 and b2, or all three.
    result = _read("blocksworld", "b1 and b2 are on b3. They are clear. Your goal is that b1 is on b2.")
    assert not [f for f in result.extraction.init if f.predicate == "clear"]
    assert "unplaced_sentence" in _warned(result)
    # "Both" means two.
    three = _read("blocksworld", "b1, b2 and b3 are on the table. Both of them are clear. "
                                 "Your goal is that b1 is on b2.")
    assert not [f for f in three.extraction.init if f.predicate == "clear"]


def test_what_i_would_like_introduces_a_goal_only() -> None:
    goal = _read("blocksworld", "b1 is on the table. b2 is on the table. "
                                "What I would like is that b1 ends up on top of b2.")
    assert goal.extraction.goal == (Fact("on", ("b1", "b2")),)
    # Not worded as a goal, the sentence is no fact either: reported, not read as the start.
    plain = _read("blocksworld", "b1 is on the table. What I would like is that b1 is on b2.")
    assert Fact("on", ("b1", "b2")) not in plain.extraction.init
