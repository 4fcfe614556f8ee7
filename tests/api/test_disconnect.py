"""A client that hangs up does not leave a planner running (POST /v1/solve and /v1/plans)."""

from __future__ import annotations

import json
import socket
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import httpx
import pytest
from conftest import BENCH, Server, start_server
from support.slow import marked_processes, wait_for

HARD = BENCH / "llmp" / "floortile" / "p10.pddl"
pytestmark = pytest.mark.skipif(not HARD.is_file(), reason="needs ../shared/bench")


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Server, str]]:
    tmp = tmp_path_factory.mktemp("disconnect")
    mark = uuid.uuid4().hex
    srv = start_server(tmp, database_url=f"sqlite+aiosqlite:///{tmp / 'duplex.db'}",
                       env={"DUPLEX_TEST_MARK": mark,
                            "DUPLEX_MAX_REQUEST_PLANNER_TIME_LIMIT_S": "120"})
    yield srv, mark
    srv.stop()


def _hang_up(url: str, path: str, body: dict[str, object], mark: str,
             ready: Callable[[], object] = lambda: True) -> None:
    """Send the request on a raw socket, wait until the server's planner runs (and ``ready``
    holds), then close."""
    host, port = url.removeprefix("http://").split(":")
    payload = json.dumps(body).encode()
    head = (f"POST {path} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(payload)}\r\n\r\n").encode()
    with socket.create_connection((host, int(port))) as conn:
        conn.sendall(head + payload)
        wait_for(lambda: marked_processes(mark), 20.0, "no planner started")
        wait_for(ready, 20.0, "not ready to hang up")
    # Leaving the block closed the connection while the planner was running.


def test_solve_planner_stops_when_the_client_hangs_up(server: tuple[Server, str]) -> None:
    srv, mark = server
    body = {"domain": "floortile", "problem_pddl": HARD.read_text(), "time_limit": 60}
    _hang_up(srv.url, "/v1/solve", body, mark)
    wait_for(lambda: not marked_processes(mark), 5.0, "a planner outlived its client")
    assert httpx.get(srv.url + "/healthz").status_code == 200


def test_plans_fast_path_stops_and_the_job_is_cancelled(server: tuple[Server, str]) -> None:
    srv, mark = server
    tiles = HARD.read_text()
    from app.planning.model.extraction import Extraction
    from app.planning.model.pddl import parse_task, rename_problem_domain

    domain = (Path(__file__).resolve().parents[2] / "domains" / "floortile" / "domain.pddl")
    task = parse_task(domain.read_text(), rename_problem_domain(tiles, "floortile"))
    facts = Extraction.from_problem(task.problem).to_json()
    # The initial state travels as observation facts; the goal in words the glossary reads.
    goal_words = " ".join(
        f"{f['args'][0]} should be painted {f['args'][1]}." for f in facts["goal"]
    )
    body = {"domain": "floortile", "task": f"Your goal is to paint the tiles. {goal_words}",
            "observation": {"objects": facts["objects"], "init": facts["init"]},
            "options": {"time_limit": 60}}
    # The job's row is written alongside the fast path: hang up once it is there.
    _hang_up(srv.url, "/v1/plans", body, mark,
             ready=lambda: httpx.get(srv.url + "/v1/jobs").json()["items"])
    wait_for(lambda: not marked_processes(mark), 5.0, "a planner outlived its client")
    jobs = httpx.get(srv.url + "/v1/jobs").json()["items"]
    assert jobs, "the job was stored"
    latest = jobs[0]
    wait_for(lambda: httpx.get(srv.url + f"/v1/jobs/{latest['id']}").json()["status"] != "running",
             10.0, "the job stayed running")
    final = httpx.get(srv.url + f"/v1/jobs/{latest['id']}").json()
    assert final["status"] == "cancelled", final
    assert final["failure_reason"] == "cancelled"
