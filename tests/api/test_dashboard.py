"""The dashboard (app/static/dashboard.html) in a real headless Chromium against ``duplex serve``.

Debian's ``chromium`` package is the browser and Playwright's Python package drives it (never its
own browser download). The fast model misses the (arm-empty) fact, so the fast path fails and the
slow model repairs the job: the page must show the job appear, turn succeeded, and its page the
whole story. Screenshots go to ``test-artifacts/`` at the repository root.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import ROOT, Server, start_server
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    TASK,
    blocksworld_only,
    repair_answer,
)

sync_api = pytest.importorskip(
    "playwright.sync_api", reason="the Python package 'playwright' is not installed "
    "(pip install playwright; it drives /usr/bin/chromium, no browser download)")

CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = ROOT / "test-artifacts"

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium: install "
                                "Debian's 'chromium' package (apt-get install -y chromium)")

WAIT_MS = 20_000


@dataclass(frozen=True)
class Service:
    server: Server
    fast: FakeLLM
    slow: FakeLLM
    release: threading.Event
    """The slow model answers once this is set, so a test sees the job before it is final."""


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    tmp = tmp_path_factory.mktemp("dashboard")
    # Blocksworld alone: a faster start, independent of the other domains' start-up checks.
    domains = blocksworld_only(tmp)
    release = threading.Event()

    def repair(request: dict[str, Any]) -> Reply:
        release.wait(WAIT_MS / 1000)
        return Reply.json(repair_answer(GOOD_EXTRACTION))

    with FakeLLM() as fast, FakeLLM() as slow:
        fast.set_default(Reply.json(MISSING_ARM_EMPTY))
        slow.set_default(repair)
        server = start_server(tmp, database_url=f"sqlite+aiosqlite:///{tmp / 'duplex.db'}", env={
            "DUPLEX_FAST_LLM_BASE_URL": fast.url, "DUPLEX_FAST_LLM_MODEL": "small-model",
            "DUPLEX_SLOW_LLM_BASE_URL": slow.url, "DUPLEX_SLOW_LLM_MODEL": "large-model",
            "DUPLEX_DOMAINS_DIR": str(domains),
        })
        try:
            yield Service(server, fast, slow, release)
        finally:
            release.set()
            server.stop()


@dataclass
class Tab:
    """A fresh Chromium page and every script or console error it reported."""

    page: Any
    errors: list[str]
    requests: list[str]
    """Every URL the page fetched, in order."""


@pytest.fixture
def tab() -> Iterator[Tab]:
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=str(CHROMIUM), args=["--no-sandbox", "--disable-gpu"])
        context = browser.new_context(viewport={"width": 1280, "height": 900})
        opened = Tab(context.new_page(), [], [])
        opened.page.on("request", lambda r: opened.requests.append(r.url))
        opened.page.on("pageerror", lambda exc: opened.errors.append(f"page error: {exc}"))
        # A failed load is logged by URL from the response; the console repeats it without one.
        opened.page.on("console", lambda msg: opened.errors.append(f"console: {msg.text}")
                       if msg.type == "error" and "Failed to load resource" not in msg.text
                       else None)
        opened.page.on("response", lambda r: opened.errors.append(f"HTTP {r.status} {r.url}")
                       if r.status >= 400 else None)
        opened.page.set_default_timeout(WAIT_MS)
        sync_api.expect.set_options(timeout=WAIT_MS)  # 5 s by default: short on a busy machine
        yield opened
        context.close()
        browser.close()


def _shot(page: Any, name: str) -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / name
    page.screenshot(path=str(path), full_page=True)
    print(f"screenshot: {path}")
    return path


def test_dashboard_follows_a_job_from_fast_failure_to_slow_success(
        service: Service, tab: Tab) -> None:
    expect, page = sync_api.expect, tab.page
    page.goto(service.server.url + "/")
    expect(page.locator("#no-jobs")).to_be_visible()
    _shot(page, "dashboard-empty.png")

    with httpx.Client(base_url=service.server.url, timeout=30) as http:
        created = http.post("/v1/plans", json={"domain": "blocksworld", "task": TASK})
        assert created.status_code == 202, created.text
        job_id = created.json()["id"]

        # The list polls on its own: the job shows up while the slow model still thinks ...
        row = page.locator(f'tr.job[data-id="{job_id}"]')
        expect(row).to_be_visible()
        status = row.locator("td.status")
        expect(status).to_have_text(re.compile("^(queued|running)$"))
        expect(page.locator("#no-jobs")).to_have_count(0)
        # ... and turns succeeded without a reload once the model answers.
        service.release.set()
        expect(status).to_have_text("succeeded")
        expect(row).to_contain_text("slow")
        _shot(page, "dashboard-jobs.png")

        job = http.get(f"/v1/jobs/{job_id}").json()
        history = http.get(f"/v1/jobs/{job_id}/attempts").json()["items"]
    assert job["status"] == "succeeded" and len(history) == 2

    row.click()
    expect(page).to_have_url(re.compile(f"#job={job_id}$"))
    expect(page.locator("#job-status")).to_have_text("succeeded")
    expect(page.locator("h2")).to_contain_text(job_id)

    # The timeline: the failed fast attempt, then the slow repair that succeeded.
    cards = page.locator(".card.attempt")
    expect(cards).to_have_count(2)
    expect(cards.nth(0).locator("h3")).to_contain_text("fast")
    expect(cards.nth(0).locator("h3")).to_contain_text("failed")
    expect(cards.nth(0).locator("h3")).to_contain_text("unsolvable")
    expect(cards.nth(1).locator("h3")).to_contain_text("slow")
    expect(cards.nth(1).locator("h3")).to_contain_text("succeeded")

    # One LLM call each, with model, tokens and latency; opening one shows prompt and response.
    fast_call, slow_call = cards.nth(0).locator(".llm-call"), cards.nth(1).locator(".llm-call")
    expect(fast_call).to_have_count(1)
    expect(slow_call).to_have_count(1)
    expect(fast_call.locator("summary")).to_contain_text("small-model")
    summary = slow_call.locator("summary")
    expect(summary).to_contain_text("large-model")
    expect(summary).to_have_text(re.compile(r"\d+ \+ \d+ tokens · \d+\.\d\d s"))
    summary.click()
    response = slow_call.locator("pre").nth(1)
    expect(response).to_be_visible()
    expect(response).to_contain_text("the arm-empty fact was missing")
    expect(slow_call.locator("pre").nth(0)).to_contain_text(TASK)

    # The fast attempt's diagnostics, as stored.
    diagnostics = cards.nth(0).locator(".diagnostics li")
    expect(diagnostics).to_have_count(len(history[0]["diagnostics"]))
    assert history[0]["diagnostics"], history[0]
    first = history[0]["diagnostics"][0]
    expect(diagnostics.nth(0)).to_contain_text(f"{first['code']}: {first['message']}")

    # The plan in plain words, step by step, as the API gives it.
    steps = page.locator("#steps li .words")
    expect(steps).to_have_text(job["plan_words"])
    assert len(job["plan_words"]) == len(job["plan"]) == 4

    # The revision diff: the repair added exactly the missing fact.
    diff = cards.nth(1).locator(".revision-diff")
    expect(diff).to_be_visible()
    added = [t.strip() for t in diff.locator("span.add").all_inner_texts()]
    removed = [t.strip() for t in diff.locator("span.del").all_inner_texts()]
    assert any("(arm-empty)" in line for line in added), added
    assert not any("(arm-empty)" in line for line in removed), removed
    expect(cards.nth(0).locator(".revision-diff")).to_have_count(0)
    _shot(page, "dashboard-job.png")

    # A final job no longer changes, so its page stops polling (the list polls every 2 s).
    polled = len(tab.requests)
    page.wait_for_timeout(2_000)
    assert tab.requests[polled:] == [], tab.requests[polled:]

    # The Jobs link leads back to the list.
    page.locator("#nav-jobs").click()
    expect(page.locator(f'tr.job[data-id="{job_id}"]')).to_be_visible()
    assert not tab.errors, tab.errors


def test_dashboard_shows_an_unknown_job_as_an_error(service: Service, tab: Tab) -> None:
    tab.page.goto(service.server.url + "/dashboard#job=0123456789abcdef")
    sync_api.expect(tab.page.locator("p.error")).to_contain_text("not_found")
    # The one failure is the API's answer for that job; no script failed.
    assert tab.errors == [f"HTTP 404 {service.server.url}/v1/jobs/0123456789abcdef"], tab.errors
