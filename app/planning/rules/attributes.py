"""Attribute wordings: "the surface condition of p1 is smooth", "p1 has a surface condition of
smooth" and "p1's surface condition is smooth" state one fact, so a template worded one way also
reads the other two (``compile_templates`` ranks them below every written-out template)."""

from __future__ import annotations

import re

_WORDS = r"(?P<words>[a-z][a-z\-]*(?: [a-z][a-z\-]*)*?)"
_SHAPES = (
    re.compile(rf"^the {_WORDS} of \{{(?P<owner>\d+)\}} is \{{(?P<value>\d+)\}}$"),
    re.compile(rf"^\{{(?P<owner>\d+)\}} has (?:a|an|the) {_WORDS} of \{{(?P<value>\d+)\}}$"),
    re.compile(rf"^\{{(?P<owner>\d+)\}}'s {_WORDS} is \{{(?P<value>\d+)\}}$"),
)


def _article(words: str) -> str:
    return "an" if words[0] in "aeiou" else "a"


def attribute_wordings(template: str) -> tuple[str, ...]:
    """The other wordings of an attribute template (normalised, as ``normalise_clause`` gives
    it); () for a template of any other shape."""
    for shape in _SHAPES:
        match = shape.match(template)
        if match is None:
            continue
        words, owner, value = match.group("words"), match.group("owner"), match.group("value")
        if words.split()[0] in ("a", "an", "the"):
            return ()
        every = (f"the {words} of {{{owner}}} is {{{value}}}",
                 f"{{{owner}}} has {_article(words)} {words} of {{{value}}}",
                 f"{{{owner}}}'s {words} is {{{value}}}")
        return tuple(w for w in every if shape.match(w) is None)
    return ()
