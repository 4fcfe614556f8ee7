"""Stop work when the client hangs up: a planner must not run for nobody."""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import AsyncIterator

from fastapi import Request

POLL_S = 0.25


async def _watch(request: Request, cancel: threading.Event) -> None:
    # Each check costs about half a millisecond (a cancelled receive): none at the start, when
    # the client has only just sent its request, so most short requests make one or none.
    while not cancel.is_set():
        await asyncio.sleep(POLL_S)
        if await request.is_disconnected():
            cancel.set()
            return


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
