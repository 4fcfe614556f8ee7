"""A timed-out LLM call in words: how long it waited and the setting that lets it wait longer.

The message is all a user of a slow local model reads, so it names the setting to raise: a
budget that ran out is ``DUPLEX_FAST_BUDGET_S`` (only the fast model's calls have one), a try's
own timeout ``DUPLEX_LLM_TIMEOUT_S``.
"""

from __future__ import annotations

from app.llm.client import LLMConfig
from app.llm.records import LLMCallRecord

LLM_TIMEOUT_SETTING = "DUPLEX_LLM_TIMEOUT_S"
FAST_BUDGET_SETTING = "DUPLEX_FAST_BUDGET_S"


def timeout_message(call: LLMCallRecord, config: LLMConfig, *, model: str) -> str | None:
    """The failure message of a call that ended on a timeout, else None: its cause first (the
    job's round summary quotes up to the first ``"; "``), then the client's own words.
    ``model`` says whose call it was ("fast", "slow")."""
    timeout = call.timeout
    if timeout is None:
        return None
    if timeout.budget:
        # Each try is bounded by the try timeout as well: a budget raised past it alone helps
        # nothing.
        also = f" and {LLM_TIMEOUT_SETTING}" if config.timeout_s <= timeout.limit_s else ""
        cause = (f"the {model} model gave no answer within its {timeout.limit_s:g} s budget, "
                 f"raise {FAST_BUDGET_SETTING}{also}")
    else:
        tries = call.retries + 1
        each = f" in {tries} tries" if tries > 1 else ""
        cause = (f"the {model} model gave no answer within {timeout.limit_s:g} s{each}, "
                 f"raise {LLM_TIMEOUT_SETTING}")
    return cause if call.error is None else f"{cause}; {call.error}"
