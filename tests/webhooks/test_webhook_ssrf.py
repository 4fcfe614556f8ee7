"""Webhook URLs cannot make the service call its own network (SSRF, issue 16 item 3).

Two real ``duplex serve`` processes: one with the default policy (public addresses only), one
that allows ``127.0.0.1`` and the host name ``localhost`` (``DUPLEX_WEBHOOK_ALLOW``) and trusts a
CA made here (``SSL_CERT_FILE``). Real receivers listen on 127.0.0.1, over HTTP and over TLS; a
refused URL must never reach them. A URL whose literal address or credentials decide it is a 422
at submission; a host name is resolved at delivery, where a refusal is a recorded failed try,
and the connection goes to the address that was checked.
"""

from __future__ import annotations

import re
import shutil
import ssl
import subprocess
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from ipaddress import ip_address
from pathlib import Path
from typing import Any

import httpcore
import pytest
from conftest import Server
from pydantic import ValidationError
from support.api import P02_TASK, assert_problem, launch, wait_up
from support.slow import db_rows, wait_for

from app.config import Settings
from app.webhooks.address import AddressKind, AddressPolicy, address_kind, url_refusal
from app.webhooks.deliver import WebhookSender, connection_pool, send_once

ALLOWED = "127.0.0.1,localhost"
"""What the opened server lets webhooks reach besides public addresses."""
DELIVERY_S = 15.0


@dataclass(frozen=True)
class Seen:
    """One request a receiver got."""

    host: str | None
    path: str
    sni: str | None
    peer: str


class Receiver:
    """A real webhook receiver on 127.0.0.1 (TLS when given a context): records every request,
    answers 200."""

    def __init__(self, tls: ssl.SSLContext | None = None) -> None:
        self.seen: list[Seen] = []
        self.sni: list[str | None] = []
        receiver = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:
                self.rfile.read(int(self.headers.get("Content-Length") or 0))
                receiver.seen.append(Seen(self.headers.get("Host"), self.path,
                                          receiver.sni[-1] if receiver.sni else None,
                                          self.client_address[0]))
                self.send_response(200)
                self.send_header("Content-Length", "0")
                self.end_headers()

            def log_message(self, format: str, *args: Any) -> None:
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        if tls is not None:
            tls.sni_callback = self._note_sni
            self.server.socket = tls.wrap_socket(self.server.socket, server_side=True)
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    def _note_sni(self, _socket: ssl.SSLSocket, name: str | None, _context: ssl.SSLContext
                  ) -> None:
        self.sni.append(name)

    @property
    def port(self) -> int:
        return int(self.server.server_address[1])

    def __enter__(self) -> Receiver:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.shutdown()
        self.server.server_close()


@dataclass(frozen=True)
class Certs:
    ca: Path
    localhost: tuple[Path, Path]
    """Certificate and key for the name ``localhost``, signed by ``ca``."""
    elsewhere: tuple[Path, Path]
    """Certificate and key for ``elsewhere.test``, signed by ``ca``."""


def _make_certs(folder: Path) -> Certs:
    openssl = shutil.which("openssl")
    if openssl is None:
        pytest.skip("the openssl command is needed to make the test CA")

    def run(*args: str) -> None:
        subprocess.run([openssl, *args], cwd=folder, check=True, capture_output=True)

    ec = ("-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes")
    run("req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.pem", "-days", "2",
        "-subj", "/CN=duplex test CA", "-addext", "basicConstraints=critical,CA:TRUE",
        "-addext", "keyUsage=critical,keyCertSign,cRLSign")
    leaves = {}
    for name in ("localhost", "elsewhere.test"):
        (folder / f"{name}.ext").write_text(
            f"subjectAltName=DNS:{name}\nbasicConstraints=CA:FALSE\n"
            "extendedKeyUsage=serverAuth\nsubjectKeyIdentifier=hash\n"
            "authorityKeyIdentifier=keyid,issuer\n")
        run("req", *ec, "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}")
        run("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
            "-CAcreateserial", "-out", f"{name}.pem", "-days", "2", "-extfile", f"{name}.ext")
        leaves[name] = (folder / f"{name}.pem", folder / f"{name}.key")
    return Certs(folder / "ca.pem", leaves["localhost"], leaves["elsewhere.test"])


def _tls(cert: tuple[Path, Path]) -> ssl.SSLContext:
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(*cert)
    return context


@dataclass(frozen=True)
class Services:
    strict: Server
    strict_db: Path
    opened: Server
    opened_db: Path
    certs: Certs = field(repr=False)


@pytest.fixture(scope="module")
def services(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Services]:
    tmp = tmp_path_factory.mktemp("ssrf")
    certs = _make_certs(tmp_path_factory.mktemp("certs"))
    strict_db, opened_db = tmp / "strict" / "duplex.db", tmp / "opened" / "duplex.db"
    # Both start at once: a start-up costs seconds of CPU.
    strict = launch(tmp / "strict", f"sqlite+aiosqlite:///{strict_db}", {
        "DUPLEX_WEBHOOK_ALLOW_PRIVATE": "0", "DUPLEX_WEBHOOK_ALLOW": "",
        "DUPLEX_WEBHOOK_TIMEOUT_S": "5"})
    opened = launch(tmp / "opened", f"sqlite+aiosqlite:///{opened_db}", {
        "DUPLEX_WEBHOOK_ALLOW_PRIVATE": "0", "DUPLEX_WEBHOOK_ALLOW": ALLOWED,
        "DUPLEX_WEBHOOK_TIMEOUT_S": "5", "SSL_CERT_FILE": str(certs.ca)})
    try:
        yield Services(wait_up(strict), strict_db, wait_up(opened), opened_db, certs)
    finally:
        strict.stop()
        opened.stop()


def _plan(server: Server, webhook_url: str) -> Any:
    with server.client() as client:
        return client.post("/v1/plans", json={"domain": "blocksworld", "task": P02_TASK,
                                              "options": {"webhook_url": webhook_url}})


def _deliveries(database: Path, job_id: str, count: int = 1) -> list[tuple[Any, ...]]:
    """The job's recorded tries, once there are ``count`` of them."""
    sql = ("SELECT attempt_no, status_code, error FROM webhook_deliveries WHERE job_id = ? "
           "ORDER BY attempt_no")
    rows: list[tuple[Any, ...]] = wait_for(
        lambda: (found := db_rows(database, sql, job_id)) and len(found) >= count and found,
        DELIVERY_S, f"fewer than {count} deliveries recorded")
    return rows


# Every spelling of an address the default policy refuses; {port} is a live receiver's.
REFUSED_LITERALS = [
    "http://127.0.0.1:{port}/hook",
    "http://2130706433:{port}/hook",            # 127.0.0.1 as one number
    "http://0x7f000001:{port}/hook",            # ... in hex
    "http://127.1:{port}/hook",                 # ... shortened
    "http://0177.0.0.1:{port}/hook",            # ... in octal
    "http://[::1]:{port}/hook",
    "http://[::ffff:127.0.0.1]:{port}/hook",    # v4-mapped v6
    "http://[64:ff9b::127.0.0.1]:{port}/hook",  # NAT64
    "http://[2002:7f00:1::]:{port}/hook",       # 6to4
    "http://0.0.0.0:{port}/hook",
    "http://[::]:{port}/hook",
    "http://169.254.169.254/latest/meta-data/",
    "http://10.0.0.1/hook",
    "http://172.16.0.1/hook",
    "http://192.168.1.1/hook",
    "http://100.64.0.1/hook",
    "http://[fd00::1]/hook",
    "http://[fe80::1]/hook",
    "http://224.0.0.1/hook",
    "http://[ff02::1]/hook",
    "http://240.0.0.1/hook",
]


@pytest.mark.parametrize("template", REFUSED_LITERALS)
def test_a_url_naming_a_refused_address_is_a_422(services: Services, template: str) -> None:
    with Receiver() as receiver:
        response = _plan(services.strict, template.format(port=receiver.port))
        body = assert_problem(response, 422, "validation_error")
        time.sleep(0.2)
    (error,) = body["errors"]
    assert error["loc"][-1] == "webhook_url", error
    assert "webhooks go to public addresses" in error["msg"] or "no webhook" in error["msg"]
    assert receiver.seen == []


@pytest.mark.parametrize("url", [
    "http://user:pw@127.0.0.1:{port}/hook",
    "http://user@127.0.0.1:{port}/hook",
    "https://user:pw@hooks.example.com/hook",
])
def test_credentials_in_the_url_are_a_422_even_where_the_address_is_allowed(
        services: Services, url: str) -> None:
    with Receiver() as receiver:
        for server in (services.strict, services.opened):
            body = assert_problem(_plan(server, url.format(port=receiver.port)), 422,
                                  "validation_error")
            assert "credentials" in body["errors"][0]["msg"]
        time.sleep(0.2)
    assert receiver.seen == []


def test_a_host_name_that_resolves_to_loopback_is_refused_at_delivery(services: Services) -> None:
    with Receiver() as receiver:
        response = _plan(services.strict, f"http://localhost:{receiver.port}/hook")
        assert response.status_code == 200, response.text
        job_id = response.json()["id"]
        ((attempt_no, status, error),) = _deliveries(services.strict_db, job_id)
        time.sleep(1.5)  # past the first backoff: a refusal is not tried again
        assert len(_deliveries(services.strict_db, job_id)) == 1
    assert (attempt_no, status) == (1, None)
    assert re.match(r"refused: localhost resolves to (127\.0\.0\.1|::1), which is loopback",
                    error), error
    assert receiver.seen == []


def test_a_host_name_is_accepted_at_submission_and_resolved_at_delivery(
        services: Services) -> None:
    response = _plan(services.strict, "http://hooks.example.invalid/hook")
    assert response.status_code == 200, response.text
    ((_, status, error),) = _deliveries(services.strict_db, response.json()["id"])
    assert status is None and error.startswith("ConnectError: cannot resolve"), error


def test_an_allowed_address_is_delivered_to_and_only_that_one(services: Services) -> None:
    with Receiver() as receiver:
        response = _plan(services.opened, f"http://127.0.0.1:{receiver.port}/hook")
        assert response.status_code == 200, response.text
        ((_, status, error),) = _deliveries(services.opened_db, response.json()["id"])
        for other in (f"http://[::1]:{receiver.port}/hook", "http://10.0.0.1/hook",
                      "http://127.0.0.2/hook"):
            assert_problem(_plan(services.opened, other), 422, "validation_error")
    assert (status, error) == (200, None)
    assert [(s.host, s.path, s.peer) for s in receiver.seen] == [
        (f"127.0.0.1:{receiver.port}", "/hook", "127.0.0.1")]


def test_an_allowed_host_name_keeps_its_host_header(services: Services) -> None:
    with Receiver() as receiver:
        response = _plan(services.opened, f"http://localhost:{receiver.port}/hook?x=1")
        assert response.status_code == 200, response.text
        ((_, status, _),) = _deliveries(services.opened_db, response.json()["id"])
    assert status == 200
    assert [(s.host, s.path, s.peer) for s in receiver.seen] == [
        (f"localhost:{receiver.port}", "/hook?x=1", "127.0.0.1")]


def test_tls_names_and_verifies_the_host_while_dialing_the_checked_address(
        services: Services) -> None:
    certs = services.certs
    with Receiver(_tls(certs.localhost)) as good, Receiver(_tls(certs.elsewhere)) as wrong:
        ok = _plan(services.opened, f"https://localhost:{good.port}/hook")
        bad = _plan(services.opened, f"https://localhost:{wrong.port}/hook")
        assert ok.status_code == bad.status_code == 200, (ok.text, bad.text)
        ((_, ok_status, ok_error),) = _deliveries(services.opened_db, ok.json()["id"])
        bad_rows = _deliveries(services.opened_db, bad.json()["id"])
    # The certificate names localhost only, not 127.0.0.1: it verified against the host name.
    assert (ok_status, ok_error) == (200, None)
    assert [(s.host, s.sni, s.peer) for s in good.seen] == [
        (f"localhost:{good.port}", "localhost", "127.0.0.1")]
    # A certificate for another name fails the try: the check is not skipped.
    assert bad_rows[0][1] is None and "CERTIFICATE_VERIFY_FAILED" in bad_rows[0][2], bad_rows
    assert wrong.seen == []


class _Recording(httpcore.AnyIOBackend):
    """AnyIO's backend, noting the host of each connection it opens."""

    def __init__(self) -> None:
        self.dialed: list[str] = []

    async def connect_tcp(self, host: str, port: int, timeout: float | None = None,
                          local_address: str | None = None,
                          socket_options: Any = None) -> httpcore.AsyncNetworkStream:
        self.dialed.append(host)
        return await super().connect_tcp(host, port, timeout, local_address, socket_options)


@pytest.mark.parametrize("allowed", [True, False])
async def test_the_connection_goes_to_the_checked_address_not_to_the_name(allowed: bool) -> None:
    policy = AddressPolicy(hosts=frozenset({"localhost"}) if allowed else frozenset())
    backend = _Recording()
    sender = WebhookSender(connection_pool(policy, backend=backend), policy, deadline_s=5.0)
    try:
        with Receiver() as receiver:
            result = await send_once(sender, f"http://localhost:{receiver.port}/hook", b"{}",
                                     {"Content-Type": "application/json"})
    finally:
        await sender.aclose()
    if allowed:
        assert result.status_code == 200, result
        # The resolved address is what was dialed: there is no lookup after the check.
        assert backend.dialed and all(address_kind(ip_address(host)) is AddressKind.LOOPBACK
                                      for host in backend.dialed), backend.dialed
        assert receiver.seen[0].host == f"localhost:{receiver.port}"
    else:
        assert result.refused and result.status_code is None, result
        assert backend.dialed == [] and receiver.seen == []


@pytest.mark.parametrize(("address", "kind"), [
    ("8.8.8.8", None),
    ("2606:4700::1111", None),
    ("::ffff:8.8.8.8", None),  # the mapped, NAT64 and 6to4 forms of a public address are public
    ("64:ff9b::808:808", None),
    ("2002:808:808::", None),
    ("127.0.0.1", AddressKind.LOOPBACK),
    ("::ffff:7f00:1", AddressKind.LOOPBACK),
    ("64:ff9b::a00:1", AddressKind.PRIVATE),
    ("::ffff:169.254.169.254", AddressKind.LINK_LOCAL),
    ("0.0.0.0", AddressKind.UNSPECIFIED),
    ("0.0.0.1", AddressKind.PRIVATE),
    ("100.64.0.1", AddressKind.NOT_GLOBAL),
    ("192.0.0.8", AddressKind.NOT_GLOBAL),
    ("fec0::1", AddressKind.NOT_GLOBAL),
    ("239.1.2.3", AddressKind.MULTICAST),
    ("255.255.255.255", AddressKind.PRIVATE),
])
def test_address_kinds(address: str, kind: AddressKind | None) -> None:
    assert address_kind(ip_address(address)) is kind


def test_the_policy_opens_what_the_settings_say() -> None:
    # The environment's text form: comma-separated, spaces, a host name's case and root dot.
    text: Any = "10.1.0.0/16, Hooks.Internal."
    policy = Settings(webhook_allow=text).webhook_policy()
    assert policy.refusal(ip_address("10.1.2.3"), host="10.1.2.3") is None
    assert policy.refusal(ip_address("::ffff:10.1.2.3"), host="x.example") is None
    assert policy.refusal(ip_address("10.2.0.1"), host="10.2.0.1") is AddressKind.PRIVATE
    assert policy.refusal(ip_address("192.168.0.9"), host="hooks.internal") is None
    assert policy.refusal(ip_address("192.168.0.9"), host="other.internal") is AddressKind.PRIVATE
    # Nothing opens multicast or the unspecified address.
    everything = AddressPolicy(allow_private=True)
    assert everything.refusal(ip_address("127.0.0.1"), host="a") is None
    assert everything.refusal(ip_address("0.0.0.0"), host="a") is AddressKind.UNSPECIFIED
    assert url_refusal("http://224.0.0.1/", everything) is not None
    bad: Any = "10.0.0.0/33"
    with pytest.raises(ValidationError, match="neither a network"):
        Settings(webhook_allow=bad)
