"""Stop work when the client hangs up: a planner must not run for nobody."""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import AsyncIterator

from fastapi import Request

GUARD_S = 0.25
"""The pause after a message that is not the hang-up: a server that answers ``receive`` at once
with empty body messages must not make the watcher spin."""


async def _watch(request: Request, cancel: threading.Event) -> None:
    # The body is read, so the server's next message is the hang-up (ASGI: ``http.disconnect``
    # once the connection is closed). One wait, no polling: ``Request.is_disconnected`` is a
    # cancelled receive per check and sees a hang-up only at the next one.
    while not cancel.is_set():
        message = await request.receive()
        if message["type"] == "http.disconnect":
            cancel.set()
            return
        await asyncio.sleep(GUARD_S)


@contextlib.asynccontextmanager
async def cancel_on_disconnect(request: Request) -> AsyncIterator[threading.Event]:
    """Yield an event that is set when the client disconnects (pass it to the planner)."""
    cancel = threading.Event()
    watcher = asyncio.create_task(_watch(request, cancel))
    try:
        yield cancel
    finally:
        watcher.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await watcher
