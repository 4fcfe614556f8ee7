"""Which job rows the session's current transaction already holds locked.

History rows take their ``seq`` from the job's highest so far. On PostgreSQL two transactions
could compute the same one, so an appender locks the job's row first. A transaction takes that
lock once: its first append does, or an UPDATE of the job did already, since an UPDATE locks
the row it changes until the transaction ends. SQLite needs none of this: it has one writer at
a time.
"""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.errors import JobNotFoundError
from app.db.models import Job

_KEY = "duplex.locked_jobs"
"""``session.info`` key: the transaction and the job ids it holds locked."""


def _held(session: Session) -> set[str] | None:
    """The current transaction's locked job ids (None on SQLite: no row locks there)."""
    if session.bind is None or session.bind.dialect.name == "sqlite":
        return None
    session.connection()  # begins the transaction if nothing has yet
    transaction = session.get_nested_transaction() or session.get_transaction()
    held: tuple[object, set[str]] | None = session.info.get(_KEY)
    if held is None or held[0] is not transaction:
        held = (transaction, set())
        session.info[_KEY] = held
    return held[1]


def lock_job(session: Session, job_id: str) -> None:
    """Hold the job's row locked (FOR UPDATE) to the end of the transaction, unless it already
    is; raise JobNotFoundError when there is no such job."""
    held = _held(session)
    if held is None or job_id in held:
        return
    locked = session.execute(select(Job.id).where(Job.id == job_id).with_for_update())
    if locked.first() is None:
        raise JobNotFoundError(job_id)
    held.add(job_id)


def note_updated(session: Session, job_id: str) -> None:
    """Record that the transaction has just updated the job's row, and so holds it locked."""
    held = _held(session)
    if held is not None:
        held.add(job_id)
