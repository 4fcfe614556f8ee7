"""Two shapes of free wording that used to give false facts: a goal sentence wrapped onto a second
line, and two phrases read as one list subject."""

from __future__ import annotations

from pathlib import Path

from app.planning.domains.spec import load_domain_dir
from app.planning.rules import extract_with_rules, split_sentences

DOMAINS = Path(__file__).resolve().parents[3] / "domains"


def _read(domain: str, text: str) -> tuple[set[str], set[str], list[str]]:
    result = extract_with_rules(load_domain_dir(DOMAINS / domain), text)
    return ({str(f) for f in result.extraction.init}, {str(f) for f in result.extraction.goal},
            [d.code for d in result.diagnostics])


def test_a_goal_sentence_wrapped_onto_a_second_line_stays_one_goal_sentence() -> None:
    text = ("robot1 is in room1. Its left and right grippers are free. ball1 is in room1 and\n"
            "ball2 is in room1. Your goal is that ball1 is in room2 and\nball2 is in room2.")
    init, goal, _ = _read("grippers", text)
    assert "(at ball2 room2)" not in init
    assert goal == {"(at ball1 room2)", "(at ball2 room2)"}
    assert "(at ball2 room1)" in init


def test_lines_that_end_a_sentence_are_still_sentences() -> None:
    assert split_sentences("b1 is clear\nb2 is on b1\ntile_0-1 tile_0-2\ntile_1-1 tile_1-2") == [
        "b1 is clear", "b2 is on b1", "tile_0-1 tile_0-2", "tile_1-1 tile_1-2"]
    # A line that ends with a name or opens with one is no continuation; one opening with "and" is.
    assert split_sentences("ball1 is in room1\nand ball2 is in room2") == [
        "ball1 is in room1 and ball2 is in room2"]
    assert split_sentences("ball1 is in\nroom1\nball2 is in room2") == [
        "ball1 is in room1", "ball2 is in room2"]


def test_a_list_of_different_kinds_where_any_object_fits_is_refused_not_read() -> None:
    init, _, codes = _read("grippers", "Rooms: room1, room2. room1 and room2, and robot1 stay in "
                                       "room1.")
    assert init == set()  # not (at room1 room1), (at room2 room1), (at robot1 room1)
    assert "mixed_list" in codes
    # The two rooms named in apposition to their count are the count's, not the list's.
    init, _, codes = _read("grippers", "There is 2 room, room1 and room2, and robot1 stay in room1.")
    assert init == {"(at-robby robot1 room1)"}
    assert "mixed_list" not in codes


def test_a_list_under_a_common_supertype_is_read() -> None:
    init, _, codes = _read("barman", "shaker1 and shot1 are clean.")
    assert init == {"(clean shaker1)", "(clean shot1)"}
    assert "mixed_list" not in codes


def test_a_sentence_about_every_object_of_a_type_the_task_does_not_name_is_reported() -> None:
    init, _, codes = _read("barman", "Both hands are empty. shaker1 is clean.")
    assert init == {"(clean shaker1)"}
    assert "no_objects_for_noun" in codes  # was silent: a sentence read as nothing
    _, _, named = _read("barman", "Your left and right hands are empty. shaker1 is clean.")
    assert "no_objects_for_noun" not in named


def test_a_one_cell_map_still_consumes_the_sentence_that_gives_its_meaning() -> None:
    text = ("You have 1 depot storeareas, 1 container storeareas, 1 hoists, 1 crates, 1 container0, "
            "1 depot48, 1 loadarea.\nDepot storeareas are: depot48-1-1\nContainer storeareas are: "
            "container-0-0\nHere is a map of depot storeareas:\n\ndepot48-1-1\n\nAccording to the "
            "map, adjacent depot storeareas are connected.\nAll depot storeareas are in depot48.")
    result = extract_with_rules(load_domain_dir(DOMAINS / "storage"), text)
    unread = [d.subject[0] for d in result.diagnostics if d.code == "unplaced_sentence"]
    assert "According to the map, adjacent depot storeareas are connected" not in unread
    assert not [f for f in result.extraction.init if f.predicate == "connected"]
