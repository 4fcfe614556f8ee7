"""Step 1b of the rule extractor: a sentence that gives the size of the grid the text draws.

The glossary's ``layout.sized_by`` phrases ("the robot is on a grid with {rows} rows and
{columns} columns") name the size of the grid drawn after them; such a sentence states no fact,
it is checked against the rows drawn and taken out. A size the drawing does not have is
reported, quoting the sentence.
"""

from __future__ import annotations

import re

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.rules.layout import Layout, drawn_grids
from app.planning.rules.objects import diagnostic
from app.planning.rules.sentences import Sentence
from app.planning.rules.templates import normalise_clause
from app.planning.rules.vocabulary import NUMBER_WORDS

_NUMBER = r"\d+|" + "|".join(w for w in NUMBER_WORDS if w not in ("a", "an"))
_SIZE_SLOT = re.compile(r"\\\{(rows|columns)\\\}")


def _pattern(phrase: str) -> re.Pattern[str]:
    body = r"\s+".join(re.escape(w) for w in phrase.split())
    return re.compile("^" + _SIZE_SLOT.sub(lambda m: f"(?P<{m.group(1)}>{_NUMBER})", body) + "$")


def _number(word: str) -> int:
    return int(word) if word.isdigit() else NUMBER_WORDS[word]


def read_grid_sizes(
    layout: Layout | None, sentences: tuple[Sentence, ...], diagnostics: list[Diagnostic]
) -> tuple[Sentence, ...]:
    """The sentences less those that give a grid's size; a size the drawing lacks is reported."""
    if layout is None or not layout.sized_by:
        return sentences
    patterns = [_pattern(p) for p in layout.sized_by]
    grids = drawn_grids(sentences)
    out: list[Sentence] = []
    for sentence in sentences:
        found = None if sentence.goal else next(
            (m for p in patterns if (m := p.match(normalise_clause(sentence.body)))), None)
        if found is None:
            out.append(sentence)
            continue
        rows = _number(found.group("rows")) if "rows" in found.groupdict() else None
        columns = _number(found.group("columns")) if "columns" in found.groupdict() else None
        grid = next((g for g in grids if g[0][0].index > sentence.index), None)
        widths = set() if grid is None else {len(row) for _, row in grid}
        drawn = (None, None) if grid is None else (len(grid), next(iter(widths)) if len(widths) == 1
                                                   else None)
        if (rows is not None and rows != drawn[0]) or (columns is not None and columns != drawn[1]):
            diagnostics.append(
                diagnostic("layout_size_mismatch", f"'{sentence.text}' gives a grid size that the "
                           "grid drawn after it does not have" if grid is not None else
                           f"'{sentence.text}' gives the size of a grid the text does not draw",
                           Severity.WARNING, sentence.text)
            )
    return tuple(out)
