"""``duplex serve``, ``worker``, ``migrate`` and ``keys``: the service's processes and its database."""

from __future__ import annotations

import argparse
import asyncio
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import TYPE_CHECKING, Any

from app.cli.common import EXIT_NOT_FOUND, EXIT_OK, CLIError, emit
from app.config import AuthMode, Settings

if TYPE_CHECKING:
    from sqlalchemy.ext.asyncio import AsyncSession


async def _prepare_database(settings: Settings) -> bool:
    """Migrate the embedded SQLite default; refuse an out-of-date shared database. Returns
    whether any unrevoked API key exists (for what ``serve`` says, never for its auth mode)."""
    from app.db import repo
    from app.db.migrate import SchemaOutOfDateError, ensure_schema

    try:
        await ensure_schema(settings.database_url, migrations=settings.migrations_dir)
    except SchemaOutOfDateError as exc:
        raise CLIError(str(exc)) from exc
    async with _session(settings) as session:
        return await repo.has_active_api_keys(session)


@asynccontextmanager
async def _session(settings: Settings) -> AsyncIterator[AsyncSession]:
    from app.db.session import make_engine, make_sessionmaker

    engine = make_engine(settings.database_url)
    try:
        async with make_sessionmaker(engine)() as session:
            yield session
    finally:
        await engine.dispose()


def _auth_notice(mode: AuthMode, keys_exist: bool) -> str:
    """What ``duplex serve`` says about its auth mode at start-up."""
    if mode is AuthMode.KEYS:
        if keys_exist:
            return "duplex: auth: keys (every API request needs an API key)"
        return ("duplex: auth: keys, and no API key exists yet: every API request is answered "
                "401 until one is made with 'duplex keys create --tenant NAME --admin'")
    text = "duplex: auth: none (no API key needed; clients on this machine only)"
    if keys_exist:
        # Said aloud: keys made for this server are not required by it.
        text += "; warning: API keys exist but are not required: set DUPLEX_AUTH=keys for that"
    return text


def cmd_serve(args: argparse.Namespace, settings: Settings) -> int:
    import uvicorn

    from app.api.auth import AuthConfigError
    from app.api.deadlines import deadline_protocol
    from app.logging_setup import configure_logging
    from app.main import create_app

    configure_logging(settings.log_level)
    try:
        app = create_app(settings, host=args.host, schema_ready=True)
    except AuthConfigError as exc:
        raise CLIError(str(exc)) from exc
    print(_auth_notice(app.state.auth_mode, asyncio.run(_prepare_database(settings))),
          file=sys.stderr)
    queue = "arq workers via Redis" if settings.redis_url else "in-process worker"
    print(f"duplex: serving on http://{args.host}:{args.port} (API docs at /docs; "
          f"slow system: {queue})", file=sys.stderr, flush=True)
    protocol = deadline_protocol(head_timeout_s=settings.request_head_timeout_s,
                                 body_timeout_s=settings.request_body_timeout_s)
    # access_log off: RequestContextMiddleware writes the one access line, with the request id.
    uvicorn.run(app, host=args.host, port=args.port, log_config=None,
                access_log=False, timeout_graceful_shutdown=30, http=protocol,
                timeout_keep_alive=settings.keep_alive_timeout_s,
                limit_concurrency=settings.limit_concurrency)
    return EXIT_OK


def cmd_worker(args: argparse.Namespace, settings: Settings) -> int:
    if not settings.redis_url:
        raise CLIError("'duplex worker' needs REDIS_URL; without it 'duplex serve' runs the slow "
                       "system in-process")
    from arq.worker import create_worker

    from app.logging_setup import configure_logging
    from workers.main import WorkerSettings, run_until_stopped

    configure_logging(settings.log_level)
    run_until_stopped(create_worker(WorkerSettings))  # type: ignore[arg-type]
    return EXIT_OK


def cmd_migrate(args: argparse.Namespace, settings: Settings) -> int:
    from app.db.migrate import schema_status, upgrade_to_head

    async def main() -> str:
        await upgrade_to_head(settings.database_url, migrations=settings.migrations_dir)
        status = await schema_status(settings.database_url, migrations=settings.migrations_dir)
        return status.current or "none"

    print(f"duplex: database at revision {asyncio.run(main())}")
    return EXIT_OK


def cmd_keys_create(args: argparse.Namespace, settings: Settings) -> int:
    from app.db import repo

    async def main() -> tuple[str, str]:
        await _prepare_database(settings)
        async with _session(settings) as session:
            row, secret = await repo.create_api_key(
                session, tenant=args.tenant, name=args.name or args.tenant, is_admin=args.admin)
            await session.commit()
            return str(row.id), str(secret)

    key_id, secret = asyncio.run(main())
    emit(args.json, {"id": key_id, "tenant": args.tenant, "admin": args.admin, "key": secret},
          f"API key for tenant '{args.tenant}'{' (admin)' if args.admin else ''}, shown once:\n"
          f"{secret}")
    return EXIT_OK


def cmd_keys_list(args: argparse.Namespace, settings: Settings) -> int:
    from app.db import repo

    async def main() -> list[dict[str, Any]]:
        await _prepare_database(settings)
        async with _session(settings) as session:
            rows = await repo.list_api_keys(session, tenant=args.tenant)
            # Never the hash: the prefix is what tells keys apart.
            return [{"id": k.id, "tenant": k.tenant, "name": k.name, "prefix": k.prefix,
                     "admin": k.is_admin, "created_at": k.created_at.isoformat(),
                     "revoked_at": k.revoked_at.isoformat() if k.revoked_at else None}
                    for k in rows]

    items = asyncio.run(main())
    lines = [f"{k['id']}  prefix={k['prefix']}  tenant={k['tenant']}  name={k['name']}"
             f"{'  admin' if k['admin'] else ''}  created {k['created_at']}"
             f"{'  revoked ' + k['revoked_at'] if k['revoked_at'] else ''}" for k in items]
    emit(args.json, {"items": items}, "\n".join(lines) or "no API keys")
    return EXIT_OK


def cmd_keys_revoke(args: argparse.Namespace, settings: Settings) -> int:
    from app.api.auth import KEY_CACHE_TTL_S
    from app.db import repo

    async def main() -> bool:
        await _prepare_database(settings)
        async with _session(settings) as session:
            revoked = bool(await repo.revoke_api_key(session, key_id=args.key_id))
            await session.commit()
            return revoked

    if not asyncio.run(main()):
        print(f"duplex: no active key with id '{args.key_id}' (see 'duplex keys list')",
              file=sys.stderr)
        return EXIT_NOT_FOUND
    emit(args.json, {"id": args.key_id, "revoked": True},
          f"revoked key {args.key_id}: servers refuse it within {KEY_CACHE_TTL_S:g} s")
    return EXIT_OK
