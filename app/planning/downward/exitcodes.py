"""What a component's ending means: Fast Downward's exit codes (``driver/returncodes.py`` of the
wheel), our own stops (timeout, cancel) and the shapes of a failed start, mapped to an outcome
and one line a person can act on."""

from __future__ import annotations

import enum
import signal
from dataclasses import dataclass

from app.planning.downward.configs import DEFAULT_CONFIG, PlannerConfig
from app.planning.downward.process import SEARCH_OUT_OF_MEMORY, Run, SolverLimits, Stop

# Quoted planner reasons are cut to this so a message stays one readable line.
REASON_CHARS = 300

SUCCESS = 0
PLAN_FOUND_CODES = frozenset({0, 1, 2, 3})  # 1-3: plan found, then out of memory/time
TRANSLATE_UNSOLVABLE = 10
SEARCH_UNSOLVABLE = 11
SEARCH_UNSOLVED_INCOMPLETE = 12
SEARCH_UNSOLVABLE_WITHIN_BOUND = 13
TRANSLATE_OUT_OF_MEMORY = 20
TRANSLATE_OUT_OF_TIME = 21
SEARCH_OUT_OF_TIME = 23
# SEARCH_OUT_OF_MEMORY (22) is process's: the launchers exit with it when exec finds no memory.
SEARCH_OUT_OF_MEMORY_AND_TIME = 24
TRANSLATE_INPUT_ERROR = 31
SEARCH_INPUT_ERROR = 33
SEARCH_UNSUPPORTED = 34

_PYTHON_OUT_OF_MEMORY = ("MemoryError", "[Errno 12] Cannot allocate memory")


class Outcome(enum.StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    MEMOUT = "memout"
    INVALID_INPUT = "invalid_input"
    ERROR = "error"
    CANCELLED = "cancelled"


@dataclass(frozen=True)
class Verdict:
    outcome: Outcome
    message: str


def one_line(text: str) -> str:
    line = " ".join(text.split())
    return line if len(line) <= REASON_CHARS else line[: REASON_CHARS - 3] + "..."


def _lines(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip()]


def _translator_reason(stdout: str) -> str:
    # The translator prints "Parsing...", then where it was ("Parsing domain", "->Parsing
    # action 'x'", ...), then the reason.
    lines = stdout.splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("Parsing...")]
    tail = lines[starts[0] + 1:] if starts else lines
    where: list[str] = []
    reason: list[str] = []
    for raw in tail:
        line = raw.strip().removeprefix("->")
        if not line:
            continue
        if line.startswith("Parsing "):
            if "#" not in line:
                where.append(line.removeprefix("Parsing "))
        else:
            reason.append(line)
    text = "; ".join(reason) or "no reason given"
    return one_line(f"{text} (while parsing {' > '.join(where)})" if where else text)


def _is_python_memory_error(run: Run) -> bool:
    # An interpreter that cannot even start under the limit dies with exit code 1 before Fast
    # Downward's own handler is in place: a MemoryError, or an OSError ENOMEM from a failed mmap
    # during imports (seen on CI: "[Errno 12] Cannot allocate memory: '.../importlib'").
    return run.exit_code == 1 and any(sign in run.stderr for sign in _PYTHON_OUT_OF_MEMORY)


def translate_verdict(run: Run, limits: SolverLimits) -> Verdict | None:
    """Return why the solve ends after translating, or None to go on to the search."""
    code = run.exit_code
    if run.stop is Stop.CANCELLED:
        return Verdict(Outcome.CANCELLED, "cancelled while translating")
    if run.stop is Stop.TIMED_OUT or code == TRANSLATE_OUT_OF_TIME:
        return Verdict(
            Outcome.TIMEOUT,
            f"no plan within the {limits.time_limit_s:g} s time limit: the translator did not "
            "finish grounding the task; give it more time or a smaller problem",
        )
    if code == SUCCESS:
        return None
    if code == TRANSLATE_UNSOLVABLE:
        return Verdict(Outcome.UNSOLVABLE, "proven unsolvable by the translator")
    if code == TRANSLATE_OUT_OF_MEMORY or _is_python_memory_error(run):
        return Verdict(
            Outcome.MEMOUT,
            f"the translator ran out of memory (limit {limits.memory_limit_mb} MB)",
        )
    if code == TRANSLATE_INPUT_ERROR:
        return Verdict(
            Outcome.INVALID_INPUT,
            f"the translator rejected the PDDL: {_translator_reason(run.stdout)}",
        )
    last = _lines(run.stderr)[-1:] or ["no error output"]
    return Verdict(
        Outcome.ERROR, one_line(f"the translator failed (exit code {code}): {last[0]}")
    )


def search_verdict(run: Run, config: PlannerConfig, limits: SolverLimits) -> Verdict:
    code = run.exit_code
    stderr_lines = _lines(run.stderr)
    first = stderr_lines[0] if stderr_lines else "no error output"
    if run.stop is Stop.CANCELLED:
        return Verdict(Outcome.CANCELLED, "cancelled while searching")
    if (
        run.stop is Stop.TIMED_OUT
        or code == SEARCH_OUT_OF_TIME
        or code == -signal.SIGXCPU
    ):
        return Verdict(
            Outcome.TIMEOUT,
            # Names the phase that ran out, as the translator's does (issue 27, item 8).
            f"no plan within the {limits.time_limit_s:g} s time limit ({config.name}): the "
            "search did not finish; the problem may be hard rather than wrong: retry with a "
            "larger budget",
        )
    if code in PLAN_FOUND_CODES:
        return Verdict(Outcome.SOLVED, f"solved by {config.name}")
    if code == SEARCH_UNSOLVABLE:
        return Verdict(
            Outcome.UNSOLVABLE,
            "proven unsolvable: no reachable state satisfies the goal",
        )
    if code == SEARCH_UNSOLVED_INCOMPLETE:
        return Verdict(
            Outcome.UNSOLVABLE,
            f"no plan found: {config.name}'s search is incomplete and gave up, so the task is "
            "unsolvable as far as we know (not proven)",
        )
    if code == SEARCH_UNSOLVABLE_WITHIN_BOUND:
        return Verdict(Outcome.UNSOLVABLE, "no plan within the search's cost bound")
    if code in (SEARCH_OUT_OF_MEMORY, SEARCH_OUT_OF_MEMORY_AND_TIME) or (
        _is_python_memory_error(run)
    ):
        return Verdict(
            Outcome.MEMOUT,
            f"the search ({config.name}) ran out of memory (limit {limits.memory_limit_mb} MB)",
        )
    if code == SEARCH_UNSUPPORTED:
        return Verdict(
            Outcome.INVALID_INPUT,
            one_line(
                f"planner config '{config.name}' does not support this task: {first}; "
                f"choose another config (e.g. {DEFAULT_CONFIG})"
            ),
        )
    if code == SEARCH_INPUT_ERROR:
        return Verdict(
            Outcome.INVALID_INPUT,
            one_line(f"the search rejected the translated task: {'; '.join(stderr_lines)}"),
        )
    if code == -signal.SIGKILL:
        # Not by us (we report those as timeout or cancelled): the hard CPU limit, or the
        # kernel's out-of-memory killer.
        first = "killed by SIGKILL (the CPU limit or the kernel's out-of-memory killer)"
    elif code is not None and code < 0:
        first = f"killed by {_signal_name(-code)}"
    return Verdict(
        Outcome.ERROR, one_line(f"the search failed (exit code {code}): {first}")
    )


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"
