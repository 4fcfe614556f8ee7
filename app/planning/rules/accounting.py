"""Every sentence of a task accounted for: read (with the facts it gave), filler (why), or unread.

The unread ones are mostly reported where steps 2 and 3 find them (``unplaced_sentence``,
``unread_goal_sentence``, a warning or an error); this adds an info for each of the others, so an
attempt says what became of every sentence of its text and the dashboard can mark it. A sentence a
template reads is never filler: where its reading gave no fact, it is reported unread here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.extraction import Fact, Number
from app.planning.rules.objects import diagnostic
from app.planning.rules.reader import Piece, Reading
from app.planning.rules.sentences import Sentence

_LISTED = 8
"""Facts named in one sentence's message; the subject lists them all."""

UNPLACED_SENTENCE = "unplaced_sentence"
UNREAD_GOAL_SENTENCE = "unread_goal_sentence"
UNREAD = frozenset({UNPLACED_SENTENCE, UNREAD_GOAL_SENTENCE})
"""The codes the reader reports a sentence it could not read with (the dashboard marks them)."""

SENTENCE_READ = "sentence_read"
SENTENCE_FILLER = "sentence_filler"
SENTENCE_ACCOUNT = frozenset({SENTENCE_READ, SENTENCE_FILLER})
"""The codes of this account: infos about the text, not findings about the extraction."""


def account_sentences(
    original: Sequence[Sentence], read: Sequence[tuple[Sentence, list[Piece] | None]],
    facts_by_sentence: Mapping[int, Sequence[Fact | Number]], reported: Sequence[Diagnostic],
) -> list[Diagnostic]:
    """One info per sentence of ``original`` not already reported as unread: the facts it gave
    (``sentence_read``), or why it gives none (``sentence_filler``)."""
    unread = {d.subject[0] for d in reported if d.subject and d.severity is not Severity.INFO
              and d.code in UNREAD}
    pieces_at: dict[int, list[Piece]] = {}
    seen_at: set[int] = set()
    for sentence, pieces in read:
        seen_at.add(sentence.index)
        if pieces is not None:
            pieces_at.setdefault(sentence.index, []).extend(pieces)
    found: list[Diagnostic] = []
    for sentence in original:
        if sentence.text in unread:
            continue
        facts = list(dict.fromkeys(facts_by_sentence.get(sentence.index, ())))
        if facts:
            shown = ", ".join(str(f) for f in facts[:_LISTED])
            more = f" and {len(facts) - _LISTED} more" if len(facts) > _LISTED else ""
            part = "goal" if sentence.goal else "initial state"
            found.append(diagnostic(SENTENCE_READ, f"'{sentence.text}': read as {part} facts "
                                    f"{shown}{more}", Severity.INFO, sentence.text,
                                    *(str(f) for f in facts)))
            continue
        pieces = pieces_at.get(sentence.index)
        if _lost_facts(sentence, pieces):
            # A sentence a template reads states facts: where none came of it, it is unread.
            code, severity = ((UNREAD_GOAL_SENTENCE, Severity.ERROR) if sentence.goal
                              else (UNPLACED_SENTENCE, Severity.WARNING))
            found.append(diagnostic(code, f"'{sentence.text}' reads as facts, but none could be "
                                    "stated (see the warnings about it)", severity, sentence.text))
            continue
        why = _why_filler(sentence, pieces, sentence.index in seen_at)
        found.append(diagnostic(SENTENCE_FILLER, f"'{sentence.text}': {why}", Severity.INFO,
                                sentence.text))
    return found


def _lost_facts(sentence: Sentence, pieces: list[Piece] | None) -> bool:
    """Whether a sentence read as facts gave none: not a negated initial fact the closed
    world implies, but a reading its objects could not fill (a reference no object fits)."""
    readings = [p for p in pieces or () if isinstance(p, Reading)]
    return bool(readings) and (sentence.goal or any(
        not match.negated for r in readings for alt in r.alternatives for match in alt))


def _why_filler(sentence: Sentence, pieces: list[Piece] | None, kept: bool) -> str:
    if not kept:
        return "states no fact of its own: it says what the drawn grid means, or its size"
    if pieces and any(not isinstance(p, Reading) for p in pieces):
        return "declares objects (their names or their number), states no fact"
    if sentence.cue:
        return "only opens the goal part"
    return "states nothing new: every fact it reads is already stated, or implied by the domain"
