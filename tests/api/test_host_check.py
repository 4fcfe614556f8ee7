"""DNS rebinding under ``DUPLEX_AUTH=none``: a request whose ``Host`` is not loopback,
``localhost`` or a name in ``DUPLEX_ALLOWED_HOSTS`` is refused with 421 problem details on every
path (API, dashboard and its files, event streams, ``/docs``, probes), in a real server and in
real Chromium with a name that resolves to 127.0.0.1; under ``keys`` the Host is not looked at.
"""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import pytest
from conftest import Server, start_server
from support.api import assert_problem

from app.api.auth import host_name, is_allowed_host
from app.config import AuthMode, Settings
from app.main import create_app

ALLOWED = "duplex.test, Robot-Host"

pytestmark = pytest.mark.timeout(180)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    tmp = tmp_path_factory.mktemp("host-check")
    served = start_server(tmp, database_url=f"sqlite+aiosqlite:///{tmp / 'duplex.db'}",
                          env={"DUPLEX_AUTH": "none", "DUPLEX_ALLOWED_HOSTS": ALLOWED})
    try:
        yield served
    finally:
        served.stop()


def _port(server: Server) -> int:
    port = urlsplit(server.url).port
    assert port is not None
    return port


@pytest.mark.parametrize(("header", "name"), [
    ("127.0.0.1", "127.0.0.1"), ("127.0.0.1:8000", "127.0.0.1"), ("LOCALHOST:1", "localhost"),
    ("[::1]", "::1"), ("[::1]:8000", "::1"), ("localhost:", "localhost"),
    ("::1", None), ("[::1", None), ("[::1]x", None), ("[127.0.0.1]", None),
    ("localhost:80x", None), ("localhost:\uff18\uff10", None), ("", None), (":80", None),
])
def test_host_name(header: str, name: str | None) -> None:
    assert host_name(header) == name


@pytest.mark.parametrize(("header", "allowed"), [
    ("127.0.0.1:5", True), ("127.9.8.7", True), ("localhost", True), ("[::1]:5", True),
    ("[::ffff:127.0.0.1]", True), ("duplex.test:8000", True), ("robot-host", True),
    ("evil.example", False), ("evil.example:8000", False), ("127.0.0.1.evil.example", False),
    ("localhost.evil.example", False), ("127.1", False), ("2130706433", False),
    ("0.0.0.0", False), ("192.168.1.2", False), ("[fe80::1]", False), ("duplex.test.", False),
    ("sub.duplex.test", False), ("evil.example@127.0.0.1", False),
])
def test_is_allowed_host(header: str, allowed: bool) -> None:
    assert is_allowed_host(header, frozenset({"duplex.test", "robot-host"})) is allowed


def test_allowed_hosts_setting(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DUPLEX_ALLOWED_HOSTS", ALLOWED)
    assert Settings().allowed_hosts == ("duplex.test", "robot-host")
    for bad in ("http://duplex.test", "duplex.test:8000", "a/b", "[::1]"):
        monkeypatch.setenv("DUPLEX_ALLOWED_HOSTS", bad)
        with pytest.raises(ValueError, match="DUPLEX_ALLOWED_HOSTS"):
            Settings()


# Every kind of path: API reads and writes, the dashboard and its files, an event stream, the
# API docs, the probes and metrics. The refusal comes before routing, whatever the path.
PATHS = [("GET", "/v1/jobs"), ("GET", "/v1/jobs/0123456789abcdef/events"),
         ("POST", "/v1/domains"), ("DELETE", "/v1/domains/blocksworld"), ("GET", "/"),
         ("GET", "/dashboard"), ("GET", "/dashboard/assets/core.js"), ("GET", "/docs"),
         ("GET", "/openapi.json"), ("GET", "/healthz"), ("GET", "/readyz"), ("GET", "/metrics")]


def test_a_foreign_host_is_refused_on_every_path(server: Server) -> None:
    port = _port(server)
    with server.client() as client:
        for host in ("evil.example", f"evil.example:{port}", f"127.0.0.1.nip.io:{port}",
                     "localhost.evil.example", "127.1"):
            for method, path in PATHS:
                response = client.request(method, path, headers={"Host": host},
                                          json={} if method == "POST" else None)
                body = assert_problem(response, 421, "misdirected_request")
                assert "DUPLEX_ALLOWED_HOSTS" in body["detail"], (host, path)
        assert client.get("/v1/jobs").status_code == 200  # the Host httpx sends: 127.0.0.1:port


def test_loopback_and_allowed_hosts_are_served(server: Server) -> None:
    port = _port(server)
    with server.client() as client:
        for host in ("localhost", f"localhost:{port}", f"127.0.0.1:{port}", f"[::1]:{port}",
                     f"duplex.test:{port}", "ROBOT-HOST"):
            for path in ("/v1/jobs", "/dashboard", "/dashboard/assets/core.js", "/openapi.json",
                         "/healthz", "/metrics"):
                response = client.get(path, headers={"Host": host})
                assert response.status_code == 200, (host, path, response.text)


def test_keys_mode_does_not_look_at_the_host() -> None:
    # A rebound page cannot send a key: under keys the API's own 401 is the answer.
    app = create_app(Settings(auth=AuthMode.KEYS, cache_dir=None))
    transport = httpx.ASGITransport(app=app, client=("127.0.0.1", 40000))

    async def probe() -> int:
        async with httpx.AsyncClient(transport=transport, base_url="http://evil.example") as c:
            return (await c.get("/healthz")).status_code

    assert asyncio.run(probe()) == 200


def test_the_dashboard_under_a_rebound_name_in_chromium(server: Server, tmp_path: Path) -> None:
    # Chromium resolves rebound.example to 127.0.0.1, as a rebinding DNS server would make it.
    sync_api = pytest.importorskip("playwright.sync_api")
    chromium = Path("/usr/bin/chromium")
    if not chromium.exists():
        pytest.skip("no /usr/bin/chromium")
    port = _port(server)
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=str(chromium),
            args=["--no-sandbox", "--disable-gpu",
                  "--host-resolver-rules=MAP rebound.example 127.0.0.1"])
        try:
            page = browser.new_context().new_page()
            rebound = f"http://rebound.example:{port}"
            response = page.goto(rebound + "/dashboard")
            assert response is not None and response.status == 421
            assert "misdirected_request" in page.content()
            # What the attacker's script would do from that origin: read the jobs.
            status = page.evaluate("async () => (await fetch('/v1/jobs')).status")
            assert status == 421
            assert page.goto(rebound + "/dashboard/assets/core.js").status == 421

            response = page.goto(f"http://localhost:{port}/dashboard")
            assert response is not None and response.status == 200
            sync_api.expect(page.locator("#no-jobs")).to_be_visible(timeout=20_000)
        finally:
            browser.close()
