"""``duplex domain check|add|update|get`` as real processes (``check`` alone, the others against a
real ``duplex serve`` on SQLite and PostgreSQL), and the Python client's domain methods."""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import QUICK, ROOT, Server
from support.api import backend_params, launch, new_database, wait_up
from support.tasks import LAMPS_DOMAIN, LAMPS_YAML
from test_domain_versions import FLIP_PDDL, FLIP_YAML

from app.client import AsyncDuplexClient, DuplexClient, DuplexError

pytestmark = [pytest.mark.timeout(300),
              pytest.mark.skipif(QUICK, reason="./test --quick runs no CLI process")]

BLOCKS = ROOT / "domains" / "blocksworld"
SOKOBAN = ROOT.parent / "shared" / "bench" / "ipc-classical" / "sokoban-sat08-strips"


def _duplex(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    import os

    return subprocess.run([sys.executable, "-m", "app.cli", *args], cwd=ROOT, text=True,
                          capture_output=True, timeout=180, env={**os.environ, **(env or {})})


def _files(folder: Path, **texts: str) -> dict[str, str]:
    """Write each text to ``folder/NAME`` (the keyword's ``_`` a ``.``); return the paths."""
    paths = {}
    for name, text in texts.items():
        path = folder / name.replace("_", ".")
        path.write_text(text, encoding="utf-8")
        paths[name] = str(path)
    return paths


# --- check: no server ---------------------------------------------------------------------------


def test_check_passes_a_good_domain_with_a_short_summary(tmp_path: Path) -> None:
    done = _duplex("domain", "check", str(BLOCKS / "domain.pddl"), str(BLOCKS / "domain.yaml"))
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("blocksworld (Blocksworld): fine.")
    assert "reads back as its extraction" in done.stdout and "none overlapping" in done.stdout
    as_json = _duplex("domain", "check", "--json", str(BLOCKS / "domain.pddl"),
                      str(BLOCKS / "domain.yaml"))
    report = json.loads(as_json.stdout)
    assert report["ok"] is True and report["problems"] == [] and report["templates_read"] > 20


@pytest.mark.skipif(not SOKOBAN.is_dir(), reason="../shared/bench/ipc-classical is absent")
def test_check_drafts_the_glossary_of_a_pddl_alone() -> None:
    done = _duplex("domain", "check", str(SOKOBAN / "p01-domain.pddl"))
    assert done.returncode == 0, done.stderr
    assert "glossary drafted here" in done.stdout and "no worked example" in done.stdout


def test_check_names_each_problem_and_exits_1(tmp_path: Path) -> None:
    # One template given to two predicates: neither reads, and the example loses its facts.
    overlapping = (BLOCKS / "domain.yaml").read_text().replace(
        '- "{0} is clear"', '- "{0} is clear"\n      - "{0} is on the table"')
    paths = _files(tmp_path, overlap_yaml=overlapping)
    done = _duplex("domain", "check", str(BLOCKS / "domain.pddl"), paths["overlap_yaml"])
    assert done.returncode == 1, done.stdout
    lines = done.stderr.splitlines()
    assert (f"{paths['overlap_yaml']}: predicate 'on-table': template '{{0}} is on the table' "
            "is also a template of predicate 'clear'") in done.stderr
    assert any("example: the offline reader does not read the init facts (on-table" in line
               for line in lines), lines
    assert lines[-1] == f"{paths['overlap_yaml']}: 2 problems found"

    # What the loader refuses is reported as the loader says it: the entry, the fault, the fix.
    broken = (BLOCKS / "domain.yaml").read_text().replace(
        'template: "stack {0} on top of {1}"', 'template: "stack {0}"')
    paths = _files(tmp_path, broken_yaml=broken)
    done = _duplex("domain", "check", "--json", str(BLOCKS / "domain.pddl"), paths["broken_yaml"])
    assert done.returncode == 1
    (problem,) = json.loads(done.stdout)["problems"]
    assert "action 'stack' template 'stack {0}' does not name {1} (?below)" in problem["problem"]
    assert "e.g. 'stack {0} with {1}'" in problem["problem"]

    # An example the reader does not read as its extraction: a fact, then a goal sentence,
    # said in no template's words.
    for said, found in (("l1 is unlit. Your goal is to have the lamps lit. l1 should be lit.",
                         "does not read the init facts (dark l1) from the task"),
                        ("l1 is dark. Your goal is to have the lamps lit. l1 should glow.",
                         "could not read the goal sentence 'l1 should glow'")):
        paths = _files(tmp_path, lamps_pddl=LAMPS_DOMAIN, lamps_yaml=LAMPS_YAML.replace(
            "l1 is dark. Your goal is to have the lamps lit. l1 should be lit.", said))
        done = _duplex("domain", "check", paths["lamps_pddl"], paths["lamps_yaml"])
        assert done.returncode == 1 and found in done.stderr, done.stderr


# --- add, update, get: over HTTP ----------------------------------------------------------------


@pytest.fixture(scope="module", params=backend_params())
def server(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[Server]:
    folder = tmp_path_factory.mktemp(f"domain-cli-{request.param}")
    running = wait_up(launch(folder, new_database(str(request.param), folder)))
    try:
        yield running
    finally:
        running.stop()


def test_add_update_and_get_a_domain_over_http(server: Server, tmp_path: Path) -> None:
    paths = _files(tmp_path, lamps_pddl=LAMPS_DOMAIN, lamps_yaml=LAMPS_YAML, flip_pddl=FLIP_PDDL,
                   flip_yaml=FLIP_YAML)
    url = ["--url", server.url]
    added = _duplex("domain", "add", paths["lamps_pddl"], paths["lamps_yaml"], *url)
    assert added.returncode == 0, added.stderr
    assert added.stdout.startswith("lamps (Lamps): version 1; 2 predicates, 1 action")
    # The server from the environment, as a user's shell would set it.
    got = _duplex("domain", "get", "lamps", env={"DUPLEX_URL": server.url})
    assert got.returncode == 0 and got.stdout == LAMPS_YAML, got.stderr

    updated = _duplex("domain", "update", "lamps", paths["flip_yaml"], paths["flip_pddl"],
                      "--if-match", "1", *url)
    assert updated.returncode == 0, updated.stderr
    assert updated.stdout.startswith("lamps (Flip lamps): version 2")
    stale = _duplex("domain", "update", "lamps", paths["lamps_yaml"], "--if-match", "1", *url)
    assert stale.returncode == 1 and "412 precondition_failed" in stale.stderr, stale.stderr
    old = _duplex("domain", "get", "lamps", "--version", "1", "--json", *url)
    assert json.loads(old.stdout)["yaml"] == LAMPS_YAML and json.loads(old.stdout)["version"] == 1

    builtin = _duplex("domain", "update", "blocksworld", paths["lamps_yaml"], *url)
    assert builtin.returncode == 1 and "409 conflict" in builtin.stderr
    assert "built-in" in builtin.stderr
    assert _duplex("domain", "update", "lamps", *url).returncode == 2  # no file at all
    away = _duplex("domain", "get", "lamps", "--url", "http://127.0.0.1:9")
    assert away.returncode == 2 and "no answer from the server" in away.stderr

    drafted = _duplex("domain", "add", paths["lamps_pddl"], "--id", "cli-lamps", *url)
    assert drafted.returncode == 0, drafted.stderr
    assert drafted.stdout.startswith("cli-lamps (Cli Lamps): version 1")
    assert "4 glossary entries marked drafted" in drafted.stdout
    with server.client() as client:
        assert client.delete("/v1/domains/lamps").status_code == 204
        assert client.delete("/v1/domains/cli-lamps").status_code == 204


def test_the_client_adds_updates_and_reads_yaml(server: Server) -> None:
    with DuplexClient(server.url) as duplex:
        created = duplex.add_domain(LAMPS_DOMAIN, id="sdk-lamps")
        assert created["id"] == "sdk-lamps" and created["version"] == 1
        text = duplex.domain_yaml("sdk-lamps")
        assert "drafted: true" in text
        changed = duplex.update_domain("sdk-lamps", yaml=text.replace("{0} is lit", "{0} glows"),
                                       if_match=1)
        assert changed["version"] == 2
        assert changed["predicates"]["lit"]["templates"] == ["{0} glows"]
        with pytest.raises(DuplexError) as refused:
            duplex.update_domain("sdk-lamps", pddl=FLIP_PDDL, if_match=1)
        assert refused.value.status == 412 and refused.value.code == "precondition_failed"
        assert duplex.domain("sdk-lamps", version=1)["yaml"] == text

    async def the_async_client() -> None:
        async with AsyncDuplexClient(server.url) as duplex:
            assert (await duplex.domain_yaml("sdk-lamps", version=1)) == text
            changed = await duplex.update_domain("sdk-lamps", yaml=text)
            assert changed["version"] == 3
            with pytest.raises(DuplexError) as refused:
                await duplex.add_domain(LAMPS_DOMAIN, LAMPS_YAML, id="other-id")
            assert refused.value.status == 422
            assert (await duplex.domain("sdk-lamps"))["version"] == 3

    asyncio.run(the_async_client())
    with server.client() as client:
        assert client.delete("/v1/domains/sdk-lamps").status_code == 204
