"""Planner slots: the semaphore that bounds concurrent planner runs to the cores, the wait for
one, and the refusal when none comes free in time (counted on ``duplex_planner_busy_total``).

Shared by every path that plans: the fast path, a progress report's replan, ``POST /v1/solve``
and the slow system.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import Literal

from app.metrics import Metrics
from app.pipeline.errors import BusyError


class NoPlannerSlotError(BusyError):
    """No planner slot came free within the time a request may wait for one."""

    def __init__(self, waited_s: float) -> None:
        super().__init__(f"no planner slot came free within {waited_s:g} s", waited_s)


@dataclass(frozen=True)
class BusyCount:
    """Where a request that ``NoPlannerSlotError`` refuses is counted: the metric's endpoint."""

    metrics: Metrics
    endpoint: str

    def count(self) -> None:
        self.metrics.inc("duplex_planner_busy_total",
                         "Requests refused because no planner slot came free",
                         endpoint=self.endpoint)


class PlannerSlots(asyncio.Semaphore):
    """The planner semaphore, counting the runs that wait for a slot and hold one (gauges)."""

    def __init__(self, value: int) -> None:
        super().__init__(value)
        self.size = value
        self.waiting = 0
        self.busy = 0

    async def acquire(self) -> Literal[True]:
        self.waiting += 1
        try:
            await super().acquire()
        finally:
            self.waiting -= 1
        self.busy += 1
        return True

    def release(self) -> None:
        self.busy -= 1
        super().release()


@asynccontextmanager
async def planner_slot(slots: asyncio.Semaphore, *, within_s: float | None,
                       refused: BusyCount | None = None) -> AsyncIterator[float]:
    """Hold a planner slot; yield how long the wait for it took. ``within_s``: the longest
    to wait (None: as long as it takes), past which ``NoPlannerSlotError`` is raised, counted
    on ``refused`` when the error refuses a request (None: its caller goes on without a plan)."""
    started = time.monotonic()
    if within_s is None:
        await slots.acquire()
    else:
        try:
            async with asyncio.timeout(within_s):
                await slots.acquire()
        except TimeoutError:
            if refused is not None:
                refused.count()
            raise NoPlannerSlotError(within_s) from None
    try:
        yield time.monotonic() - started
    finally:
        slots.release()
