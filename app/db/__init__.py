"""Storage: SQLAlchemy 2 async models and repository functions, SQLite or PostgreSQL.

``models`` (tables), ``types`` (portable column types), ``enums`` (stored value sets),
``session`` (engines, session factories), ``repo`` (every read and write), ``cursor`` (keyset
pagination tokens), ``migrate`` (alembic upgrade and schema status), ``errors``.
"""
