"""Storage: SQLAlchemy 2 models and repository functions, SQLite or PostgreSQL.

``models`` (tables), ``types`` (portable column types), ``enums`` (stored value sets),
``session`` (engines, session factories), ``repo`` (every read and write), ``unit_of_work``
(whole transactions of synchronous work, and the job rows they hold locked), ``cursor`` (keyset
pagination tokens), ``migrate`` (alembic upgrade, schema status, ``ensure_schema``), ``errors``.
"""
