"""Step 1b of the rule extractor: grids a task draws as rows of names, and bare name lists.

A *layout* is a run of lines that hold nothing but object names ("depot48-1-1 depot48-1-2"),
one row of a grid a line. The domain's glossary says what neighbouring cells state (key
``layout`` of domain.yaml, see domains/README.md): per direction, sentences in the glossary's
own template wording with ``{0}`` the cell and ``{1}`` its neighbour. Those sentences are read
like any other, so a layout states nothing a template does not. With ``stated_by``, the grid
means something only where the text says so ("adjacent depot storeareas are connected"); that
sentence is then read as the layout's facts. A sentence of ``sized_by`` ("a grid with 4 rows
and 3 columns") gives the size of the grid drawn after it (``grid_size``).

A *bare list* is a run of names with no separator before a plural copula ("depot48-2-2
depot48-2-1 are clear"): it reads as the list "depot48-2-2 and depot48-2-1".
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from app.planning.domains.yaml_text import load_yaml
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.rules.objects import diagnostic
from app.planning.rules.sentences import Sentence
from app.planning.rules.templates import normalise_clause
from app.planning.rules.vocabulary import ITEM

DIRECTIONS = ("right", "left", "above", "below")
"""Where the neighbour ``{1}`` is drawn from the cell ``{0}``."""

# A name, as opposed to a word: it has a digit ("tile_0-1", "depot48-1-2").
_NAME = re.compile(rf"(?=[a-z_\-]*\d){ITEM}")
_BARE_LIST = re.compile(rf"^((?:{_NAME.pattern})(?:\s+(?:{_NAME.pattern}))+)(\s+are\s.*)$")


@dataclass(frozen=True)
class Layout:
    phrases: Mapping[str, tuple[str, ...]]
    """Direction → sentences a neighbouring pair states."""
    stated_by: str = ""
    """The sentence (normalised) without which a drawn grid states nothing."""
    sized_by: tuple[str, ...] = ()
    """Sentences that give a drawn grid's size, with ``{rows}`` and ``{columns}`` slots."""


def read_layout(yaml_text: str) -> Layout | None:
    """The glossary's ``layout`` section, or None when the domain has none."""
    if not yaml_text:
        return None
    data: Any = load_yaml(yaml_text)
    section = data.get("layout") if isinstance(data, Mapping) else None
    if not isinstance(section, Mapping):
        return None
    phrases: dict[str, tuple[str, ...]] = {}
    for direction in DIRECTIONS:
        given = section.get(direction) or []
        listed = [given] if isinstance(given, str) else given
        if isinstance(listed, list) and all(isinstance(p, str) for p in listed) and listed:
            phrases[direction] = tuple(listed)
    stated = section.get("stated_by")
    sized = section.get("sized_by") or []
    sized_by = tuple(normalise_clause(p) for p in ([sized] if isinstance(sized, str) else sized)
                     if isinstance(p, str))
    return Layout(phrases, normalise_clause(stated) if isinstance(stated, str) else "", sized_by)


def _row(sentence: Sentence) -> list[str] | None:
    words = normalise_clause(sentence.body).split()
    if sentence.goal or not words or not all(_NAME.fullmatch(w) for w in words):
        return None
    return words


def join_bare_lists(sentences: tuple[Sentence, ...]) -> tuple[Sentence, ...]:
    """Read "a1 a2 are clear" as "a1 and a2 are clear"."""
    out: list[Sentence] = []
    for sentence in sentences:
        found = _BARE_LIST.match(normalise_clause(sentence.body))
        if found is not None:
            sentence = replace(sentence, body=" and ".join(found.group(1).split()) + found.group(2))
        out.append(sentence)
    return tuple(out)


Grid = list[tuple[Sentence, list[str]]]
"""A drawn grid: its rows in order, each the line that draws it and the names on it."""


def drawn_grids(sentences: tuple[Sentence, ...]) -> list[Grid]:
    """The grids the text draws: runs of consecutive lines of names only."""
    grids: list[Grid] = []
    previous = -2
    for position, sentence in enumerate(sentences):
        row = _row(sentence)
        if row is None:
            continue
        if position == previous + 1:
            grids[-1].append((sentence, row))
        else:
            grids.append([(sentence, row)])
        previous = position
    return grids


def apply_layout(
    layout: Layout | None, sentences: tuple[Sentence, ...], diagnostics: list[Diagnostic]
) -> tuple[Sentence, ...]:
    """Add the sentences each drawn grid states after its rows; drop a consumed ``stated_by``."""
    if layout is None or not layout.phrases:
        return sentences
    stated = [s for s in sentences if layout.stated_by
              and normalise_clause(s.body).endswith(layout.stated_by)]
    if layout.stated_by and not stated:
        return sentences
    added: dict[int, list[Sentence]] = {}
    for grid in drawn_grids(sentences):
        widths = {len(row) for _, row in grid}
        if len(widths) != 1:
            diagnostics.append(
                diagnostic("unread_layout", f"the rows drawn from '{grid[0][0].text}' differ in "
                           "length; their neighbours are not read", Severity.WARNING,
                           grid[0][0].text)
            )
            continue
        for r, (sentence, row) in enumerate(grid):
            facts = added.setdefault(sentence.index, [])
            for c, cell in enumerate(row):
                neighbours = {
                    "right": row[c + 1] if c + 1 < len(row) else None,
                    "left": row[c - 1] if c > 0 else None,
                    "above": grid[r - 1][1][c] if r > 0 else None,
                    "below": grid[r + 1][1][c] if r + 1 < len(grid) else None,
                }
                for direction, phrases in layout.phrases.items():
                    other = neighbours[direction]
                    if other is not None:
                        facts.extend(replace(sentence, body=p.format(cell, other)) for p in phrases)
    # A grid read (one cell too: "adjacent areas are connected" then states nothing) consumes it.
    consumed = {s.index for s in stated} if added else set()
    out: list[Sentence] = []
    for sentence in sentences:
        if sentence.index not in consumed:
            out.append(sentence)
        out.extend(added.get(sentence.index, ()))
    return tuple(out)
