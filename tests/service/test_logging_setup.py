"""JSON log lines with the request and job ids; the HTTP client libraries kept quiet."""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator

import pytest

from app.logging_setup import configure_logging, job_id_var, request_id_var


@pytest.fixture
def restore_logging() -> Iterator[None]:
    root = logging.getLogger()
    saved = (root.handlers[:], root.level,
             {n: logging.getLogger(n).level for n in ("httpx", "httpcore")})
    yield
    root.handlers[:], root.level = saved[0], saved[1]
    for name, level in saved[2].items():
        logging.getLogger(name).setLevel(level)


def test_lines_are_json_with_the_ids(restore_logging: None,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    configure_logging("INFO")
    request_token, job_token = request_id_var.set("r-1"), job_id_var.set("j-1")
    try:
        logging.getLogger("duplex.test").info("planned", extra={"steps": 3})
    finally:
        request_id_var.reset(request_token)
        job_id_var.reset(job_token)
    line = json.loads(capsys.readouterr().err.strip().splitlines()[-1])
    assert line["msg"] == "planned" and line["level"] == "info" and line["steps"] == 3
    assert (line["request_id"], line["job_id"]) == ("r-1", "j-1")


def test_http_client_request_lines_only_at_debug(restore_logging: None) -> None:
    configure_logging("INFO")
    # httpx logs every request at INFO; those lines are noise next to our own records.
    assert not logging.getLogger("httpx").isEnabledFor(logging.INFO)
    assert logging.getLogger("httpx").isEnabledFor(logging.WARNING)
    assert logging.getLogger("duplex.test").isEnabledFor(logging.INFO)
    configure_logging("DEBUG")
    assert logging.getLogger("httpcore").isEnabledFor(logging.DEBUG)
