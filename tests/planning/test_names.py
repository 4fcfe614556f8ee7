"""``normalise`` and ``squash`` are plain string operations, equal to their definitions as
regular expressions (``\\s+`` to ``_``; ``[\\s_-]+`` dropped) on every kind of space."""

from __future__ import annotations

import random
import re

import pytest

from app.planning.model.names import normalise, squash

SPACES = [" ", "\t", "\n", "\r", "\f", "\v", "\u00a0", "\u2003", "\u3000", "\x1c", "\x85",
          "\u2028"]
OTHERS = ["_", "-", "A", "b", "\u0130", "\u00df", "\u03a3", "1", "\u00e9", "(", "?"]


def _normalise_by_regex(name: str) -> str:
    return re.sub(r"\s+", "_", name.strip()).lower()


def _squash_by_regex(name: str) -> str:
    return re.sub(r"[\s_-]+", "", name.lower())


@pytest.mark.parametrize("name", ["", "  ", "Robot 1", "\tAt\u00a0Robby \n", "at-robby",
                                  "At_Robby", "a  -  b", "\u0130stanbul Room", "x\u3000y"])
def test_examples(name: str) -> None:
    assert normalise(name) == _normalise_by_regex(name)
    assert squash(name) == _squash_by_regex(name)


def test_random_strings_of_spaces_separators_and_letters() -> None:
    rng = random.Random(7)
    for _ in range(20_000):
        name = "".join(rng.choice(SPACES + OTHERS) for _ in range(rng.randint(0, 10)))
        assert normalise(name) == _normalise_by_regex(name), repr(name)
        assert squash(name) == _squash_by_regex(name), repr(name)


def test_every_character_python_calls_a_space_is_one_for_both() -> None:
    # The equality rests on this: ``\s`` in a str pattern and ``str.split()`` agree.
    for code in range(0x3100):
        char = chr(code)
        assert (re.fullmatch(r"\s", char) is not None) == char.isspace(), hex(code)
