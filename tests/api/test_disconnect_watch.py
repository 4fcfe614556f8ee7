"""The hang-up watcher: it waits on the ASGI receive, sees ``http.disconnect`` at once and stops
with its block."""

from __future__ import annotations

import asyncio
import time

from fastapi import Request
from starlette.types import Message

from app.api.disconnect import GUARD_S, cancel_on_disconnect


def _request(messages: list[Message], *, then_wait: bool = True) -> tuple[Request, list[float]]:
    """A request whose receive gives ``messages`` in turn, then waits forever (or, with
    ``then_wait`` false, answers empty body messages at once); the times of the calls."""
    calls: list[float] = []

    async def receive() -> Message:
        calls.append(time.monotonic())
        if messages:
            return messages.pop(0)
        if then_wait:
            await asyncio.Event().wait()
        return {"type": "http.request", "body": b"", "more_body": False}

    return Request({"type": "http", "method": "POST", "headers": []}, receive), calls


async def test_a_hang_up_is_seen_at_once() -> None:
    request, _ = _request([{"type": "http.disconnect"}])
    async with cancel_on_disconnect(request) as cancel:
        started = time.monotonic()
        while not cancel.is_set() and time.monotonic() - started < 2.0:
            await asyncio.sleep(0.001)
        assert cancel.is_set()
        assert time.monotonic() - started < GUARD_S


async def test_no_hang_up_leaves_the_event_clear_and_the_block_ends_the_watch() -> None:
    request, calls = _request([])
    before = asyncio.all_tasks()
    async with cancel_on_disconnect(request) as cancel:
        await asyncio.sleep(0.05)
        assert not cancel.is_set()
    assert len(calls) == 1  # one wait, no polling
    assert asyncio.all_tasks() == before  # the watcher is gone with the block


async def test_a_server_that_never_waits_does_not_make_it_spin() -> None:
    request, calls = _request([], then_wait=False)
    async with cancel_on_disconnect(request) as cancel:
        await asyncio.sleep(3 * GUARD_S)
    assert not cancel.is_set()
    assert len(calls) <= 4


async def test_a_body_message_before_the_hang_up_is_skipped() -> None:
    request, _ = _request([{"type": "http.request", "body": b"", "more_body": False},
                           {"type": "http.disconnect"}])
    async with cancel_on_disconnect(request) as cancel:
        started = time.monotonic()
        while not cancel.is_set() and time.monotonic() - started < 3.0:
            await asyncio.sleep(0.01)
        assert cancel.is_set()

