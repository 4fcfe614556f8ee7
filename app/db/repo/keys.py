"""API keys: the secret is shown once; only its sha256 is stored."""

from __future__ import annotations

import hashlib
import secrets
from collections.abc import Sequence
from datetime import datetime

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from app.db.models import ApiKey, new_id
from app.db.repo.function import repo_function
from app.db.types import utcnow

API_KEY_PREFIX = "dpx_"
"""Marks our secrets (secret scanners can match it); the random part follows."""
API_KEY_RANDOM_BYTES = 32


def hash_secret(secret: str) -> str:
    return hashlib.sha256(secret.encode("utf-8")).hexdigest()


@repo_function
def create_api_key(
    session: Session, *, tenant: str, name: str, is_admin: bool = False
) -> tuple[ApiKey, str]:
    """Create a key; return it and its secret. The secret is shown this once: only its hash
    is stored."""
    secret = API_KEY_PREFIX + secrets.token_urlsafe(API_KEY_RANDOM_BYTES)
    key = ApiKey(
        id=new_id(),
        tenant=tenant,
        name=name,
        key_hash=hash_secret(secret),
        prefix=secret[:8],
        is_admin=is_admin,
        created_at=utcnow(),
    )
    session.add(key)
    session.flush()
    return key, secret


@repo_function
def find_api_key(session: Session, secret: str) -> ApiKey | None:
    """Return the unrevoked key whose secret this is, or None."""
    statement = select(ApiKey).where(
        ApiKey.key_hash == hash_secret(secret), ApiKey.revoked_at.is_(None)
    )
    return session.scalars(statement).first()


@repo_function
def revoke_api_key(
    session: Session, *, key_id: str, now: datetime | None = None
) -> bool:
    statement = (
        update(ApiKey)
        .where(ApiKey.id == key_id, ApiKey.revoked_at.is_(None))
        .values(revoked_at=now or utcnow())
        .returning(ApiKey.id)
        .execution_options(synchronize_session=False)
    )
    return session.execute(statement).first() is not None


@repo_function
def list_api_keys(session: Session, *, tenant: str | None = None) -> Sequence[ApiKey]:
    """Return the keys (of one tenant, or all), revoked ones included, oldest first."""
    statement = select(ApiKey).order_by(ApiKey.created_at, ApiKey.id)
    if tenant is not None:
        statement = statement.where(ApiKey.tenant == tenant)
    return session.scalars(statement).all()


@repo_function
def has_active_api_keys(session: Session) -> bool:
    """Whether any unrevoked key exists (without one, the server binds only to loopback)."""
    statement = select(ApiKey.id).where(ApiKey.revoked_at.is_(None)).limit(1)
    return session.execute(statement).first() is not None
