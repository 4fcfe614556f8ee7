"""The dashboard's new-task, job and overview pages in real headless Chromium (the browser set-up
of test_dashboard): a blocksworld example submitted through the form and followed live over SSE,
its plan stepped through with the SVG towers changing; the rules extractor's unread sentences
marked; the grid and rooms pictures; the overview's charts; a job's plan cost over time while
its plan is improved; all under DUPLEX_AUTH=keys with the key typed into the page as well as
without auth. Screenshots go to ``test-artifacts/``.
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
from support.api import create_keys
from support.blocks import LARGE_FIRST_COST, LARGE_TASK, SMALL_FIRST_COST, SMALL_OPTIMAL_COST, SMALL_TASK
from support.tasks import SHELVES_DOMAIN, SHELVES_PROBLEMS
from test_dashboard import CHROMIUM, WAIT_MS, Tab, sync_api
from test_dashboard import _shot as shot
from test_dashboard import tab as tab  # the fixture, shared

pytestmark = [pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium"),
              pytest.mark.timeout(300)]


def _domains(tmp: Path, names: tuple[str, ...]) -> Path:
    folder = tmp / "domains"
    folder.mkdir()
    for name in names:
        (folder / name).symlink_to(ROOT / "domains" / name, target_is_directory=True)
    return folder


@dataclass(frozen=True)
class Live:
    server: Server
    release: threading.Event
    """The slow model answers once this is set: the page shows the job before it is final."""
    example: dict[str, Any]


@pytest.fixture(scope="module")
def live(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Live]:
    """No auth (loopback), scripted LLMs: the fast one forgets (arm-empty), the slow one repairs."""
    tmp = tmp_path_factory.mktemp("dashboard-live")
    release = threading.Event()
    with FakeLLM() as fast, FakeLLM() as slow:
        server = start_server(tmp, database_url=f"sqlite+aiosqlite:///{tmp / 'duplex.db'}", env={
            "DUPLEX_FAST_LLM_BASE_URL": fast.url, "DUPLEX_FAST_LLM_MODEL": "small-model",
            "DUPLEX_SLOW_LLM_BASE_URL": slow.url, "DUPLEX_SLOW_LLM_MODEL": "large-model",
            "DUPLEX_DOMAINS_DIR": str(_domains(tmp, ("blocksworld",))),
        })
        try:
            example = httpx.get(server.url + "/v1/domains/blocksworld").json()["example"]
            good = example["extraction"]
            forgetful = {**good, "init": [f for f in good["init"] if f["predicate"] != "arm-empty"]}
            fast.set_default(Reply.json(forgetful))

            def repair(request: Any) -> Reply:
                release.wait(WAIT_MS / 1000)
                return Reply.json({"analysis": "the arm-empty fact was missing", "extraction": good})

            slow.set_default(repair)
            yield Live(server, release, example)
        finally:
            release.set()
            server.stop()


def _block_on(page: Any, name: str) -> str | None:
    value: str | None = page.locator(f'svg.blocks g.block[data-name="{name}"]').get_attribute("data-on")
    return value


def test_submit_the_example_watch_it_live_and_step_through_the_towers(live: Live, tab: Tab) -> None:
    expect, page, url = sync_api.expect, tab.page, live.server.url
    page.goto(url + "/#new")
    expect(page.locator("#domain")).to_have_value("blocksworld")
    expect(page.locator("#domain-description")).to_contain_text("block")
    expect(page.locator("#example-task")).to_contain_text("You have 4 blocks")
    page.locator("#use-example").click()
    expect(page.locator("#task")).to_have_value(live.example["task"])
    shot(page, "pages-new-task.png")

    page.locator("#submit").click()
    expect(page).to_have_url(re.compile(r"#job=[0-9a-f]+$"))
    job_id = page.url.rsplit("=", 1)[1]
    status = page.locator("#job-status")
    expect(status).to_have_text(re.compile("^(queued|running)$"))
    expect(page.locator("#live")).to_have_text("· following live")
    expect(page.locator("#job-status").locator("..")).to_contain_text(
        re.compile("with the (fast|slow) system"))
    assert "null" not in page.locator("#view").inner_text().split("\n")  # no plan yet: nothing
    shot(page, "pages-job-running.png")

    live.release.set()
    expect(status).to_have_text("succeeded")  # pushed by the stream: nothing polls
    # The fast model's facts lacked (arm-empty): the second reading's fact is marked where the
    # text states it, and the job's plan (the slow model's) held on that reading.
    disagree = page.locator('#task-text mark.disagree[data-code="readings_disagree"]')
    expect(disagree).to_have_count(1)
    expect(disagree).to_have_attribute("title", re.compile(r"states \(arm-empty\)"))
    expect(page.locator("#job-corroborated")).to_have_text(" · corroborated by a second reading")
    expect(page.locator('.attempt[data-seq="1"] .corroboration')).to_contain_text(
        "second reading (rules): complete · facts differ")
    plan = httpx.get(f"{url}/v1/jobs/{job_id}/plan?format=json").json()
    steps = page.locator("#steps li")
    expect(steps).to_have_count(len(plan["steps"]))
    job_reads = [r for r in tab.requests if r.endswith(f"/v1/jobs/{job_id}")]
    streams = [r for r in tab.requests if r.endswith(f"/v1/jobs/{job_id}/events")]
    assert len(job_reads) == 1 and len(streams) == 1, tab.requests

    # What each step needs and changes, as the structured plan has it.
    first = plan["steps"][0]
    expect(steps.nth(0).locator(".words")).to_have_text(first["text"])
    for condition in first["preconditions"]:
        expect(steps.nth(0).locator(".needs")).to_contain_text(condition["pddl"])
    for fact in first["effects"]["add"]:
        expect(steps.nth(0).locator(".adds")).to_contain_text(
            "(" + " ".join([fact["predicate"], *fact["args"]]) + ")")

    # The towers: b1 on b2 and b3 on b4 at first, the goal's b2 on b3 and b4 on b1 at the end.
    expect(page.locator("#state-label")).to_have_text("Initial state")
    assert (_block_on(page, "b1"), _block_on(page, "b2"), _block_on(page, "b3")) == ("b2", "table", "b4")
    shot(page, "pages-plan-initial.png")
    page.locator("#step-next").click()
    expect(page.locator("#state-label")).to_contain_text("After step 1")
    expect(steps.nth(0)).to_have_class(re.compile("current"))
    held = [f["args"][0] for f in first["effects"]["add"] if f["predicate"] == "holding"]
    assert held and _block_on(page, held[0]) == "arm", held
    shot(page, "pages-plan-step1.png")
    page.locator("#step-slider").fill(str(len(plan["steps"])))
    expect(page.locator("#state-label")).to_contain_text(f"After step {len(plan['steps'])}")
    assert (_block_on(page, "b2"), _block_on(page, "b4")) == ("b3", "b1")
    shot(page, "pages-plan-final.png")

    # Final: the stream ended, and nothing more is asked of the server.
    asked = len(tab.requests)
    page.wait_for_timeout(2_000)
    assert tab.requests[asked:] == [], tab.requests[asked:]
    assert not tab.errors, tab.errors


@dataclass(frozen=True)
class Keyed:
    server: Server
    key: str


@pytest.fixture(scope="module")
def keyed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Keyed]:
    """DUPLEX_AUTH=keys, no LLM (the offline rules extractor), four domains with pictures."""
    tmp = tmp_path_factory.mktemp("dashboard-keys")
    database_url = f"sqlite+aiosqlite:///{tmp / 'duplex.db'}"
    (key,) = create_keys(database_url, ("ops", True))
    server = start_server(tmp, database_url=database_url, env={
        "DUPLEX_AUTH": "keys",
        "DUPLEX_DOMAINS_DIR": str(_domains(tmp, ("blocksworld", "grippers", "visitall", "floortile"))),
    })
    try:
        yield Keyed(server, key)
    finally:
        server.stop()


def _submit(keyed: Keyed, domain: str, first: str = "", *, observed: bool = False) -> str:
    """Plan the domain's example; ``observed``: its extraction comes as the observation too (the
    rules do not read every example whole)."""
    with keyed.server.client(headers={"Authorization": f"Bearer {keyed.key}"}) as http:
        example = http.get(f"/v1/domains/{domain}").json()["example"]
        body = {"domain": domain, "task": first + example["task"]}
        if observed:
            body["observation"] = example["extraction"]
        created = http.post("/v1/plans", json=body)
        assert created.status_code == 200 and created.json()["status"] == "succeeded", created.text
        return str(created.json()["id"])


def _type_key(tab: Tab, keyed: Keyed) -> None:
    """Open the page without a key (the server refuses it: shown), then type the key in."""
    tab.page.goto(keyed.server.url + "/")
    sync_api.expect(tab.page.locator("p.error")).to_contain_text("unauthorized")
    assert tab.errors == [f"HTTP 401 {keyed.server.url}/v1/jobs?limit=50"], tab.errors
    tab.errors.clear()
    tab.page.locator("#api-key").fill(keyed.key)
    tab.page.locator("#api-key").dispatch_event("change")
    sync_api.expect(tab.page.locator("#jobs")).to_be_visible()


def _last_step(page: Any) -> None:
    slider = page.locator("#step-slider")
    slider.fill(slider.get_attribute("max"))


def test_pages_under_keys_mark_unread_sentences_and_draw_grids_rooms_and_charts(
        keyed: Keyed, tab: Tab) -> None:
    expect, page = sync_api.expect, tab.page
    odd = "The weather is lovely today"
    blocks = _submit(keyed, "blocksworld", f"{odd}.\n")  # before the goal part: a warning
    _type_key(tab, keyed)
    page.goto(f"{keyed.server.url}/#job={blocks}")
    expect(page.locator("#job-status")).to_have_text("succeeded")
    mark = page.locator("#task-text mark.unread")
    expect(mark).to_have_count(1)
    expect(mark).to_have_text(odd)
    expect(mark).to_have_attribute("data-code", "unplaced_sentence")
    expect(page.locator("#task-legend")).to_contain_text("1 part(s) the extractor did not read")
    # The other sentences carry the rules' account: the facts each gave, as the mark's title.
    read = page.locator('#task-text mark.read[data-code="sentence_read"]')
    expect(read.first).to_have_attribute("title", re.compile(r"read as .*facts \("))
    expect(page.locator("svg.blocks")).to_be_visible()
    expect(page.locator("#cost-none")).to_have_text("no improvement ran: the plan is the first one found")
    expect(page.locator("#cost-chart")).to_have_count(0)
    shot(page, "pages-unread-marked.png")

    rooms = _submit(keyed, "grippers")
    page.goto(f"{keyed.server.url}/#job={rooms}")
    expect(page.locator("svg.grippers g.room")).to_have_count(3)
    ball = page.locator('svg.grippers g.ball[data-name="ball1"]')
    expect(ball).to_have_attribute("data-at", "room2")
    shot(page, "pages-grippers-initial.png")
    _last_step(page)
    expect(ball).to_have_attribute("data-at", "room3")
    expect(page.locator("svg.grippers g.room")).to_have_count(3)  # room2, empty now, still drawn
    shot(page, "pages-grippers-final.png")

    places = _submit(keyed, "visitall")
    page.goto(f"{keyed.server.url}/#job={places}")
    robot = page.locator("svg.grid g.robot")
    expect(robot).to_have_attribute("data-at", "place_0")
    _last_step(page)
    expect(robot).not_to_have_attribute("data-at", "place_0")
    expect(page.locator('svg.grid g.cell[data-visited="no"]')).to_have_count(0)
    shot(page, "pages-visitall-final.png")

    tiles = _submit(keyed, "floortile", observed=True)
    page.goto(f"{keyed.server.url}/#job={tiles}")
    expect(page.locator("svg.grid g.cell")).to_have_count(6)
    expect(page.locator('svg.grid g.cell[data-painted=""]')).to_have_count(6)
    _last_step(page)
    expect(page.locator('svg.grid g.cell[data-painted=""]')).not_to_have_count(6)
    shot(page, "pages-floortile-final.png")

    page.goto(f"{keyed.server.url}/#overview")
    success = page.locator("#chart-success g.bar")
    expect(success).to_have_count(4)
    expect(page.locator('#chart-success g.bar[data-label="blocksworld · fast"]')).to_have_attribute(
        "data-value", "1")
    expect(page.locator("#chart-latency g.bar")).to_have_count(6)  # all and fast: p50, p90, p99
    expect(page.locator('#chart-queue g.bar[data-label="queue depth"]')).to_have_count(1)
    expect(page.locator("#kpi-jobs b")).to_have_text("4")
    expect(page.locator("#kpi-success b")).to_have_text("100%")
    shot(page, "pages-overview.png")
    assert not tab.errors, tab.errors




def _improving(keyed: Keyed, task: str, budget_s: float) -> dict[str, Any]:
    with keyed.server.client(headers={"Authorization": f"Bearer {keyed.key}"}) as http:
        created = http.post("/v1/plans", json={"domain": "blocksworld", "task": task, "options": {
            "quality": "improve", "quality_budget_s": budget_s}})
        assert created.status_code == 200 and created.json()["status"] == "succeeded", created.text
        job: dict[str, Any] = created.json()
        return job


def _read_job(keyed: Keyed, job_id: str) -> dict[str, Any]:
    with keyed.server.client(headers={"Authorization": f"Bearer {keyed.key}"}) as http:
        job: dict[str, Any] = http.get(f"/v1/jobs/{job_id}").raise_for_status().json()
        return job


def _costs(page: Any) -> list[float]:
    points = page.locator("#cost-chart circle.point")
    return [float(points.nth(k).get_attribute("data-cost")) for k in range(points.count())]


def test_a_job_being_improved_charts_its_plan_cost_over_time_live(keyed: Keyed, tab: Tab) -> None:
    expect, page = sync_api.expect, tab.page
    # 14 blocks: no proof within the budget, so the page sees the search run, then end.
    large = _improving(keyed, LARGE_TASK, 8)
    _type_key(tab, keyed)
    page.goto(f"{keyed.server.url}/#job={large['id']}")
    card = page.locator("#cost-card")
    # Both in one look: the search may end any moment after.
    page.wait_for_function("document.querySelector('#cost-card')?.dataset.state === 'running'"
                           " && document.getElementById('live').textContent === '· following live'")
    expect(page.locator("#cost-chart circle.point").first).to_have_attribute(
        "data-cost", str(LARGE_FIRST_COST))
    shot(page, "pages-cost-running.png")
    expect(card).to_have_attribute("data-state", "finished", timeout=60_000)
    expect(page.locator("#live")).to_have_text("")
    job = _read_job(keyed, large["id"])
    held = job["improvement"]["plans"]
    assert len(held) >= 2 and job["cost"] < LARGE_FIRST_COST, job["improvement"]
    expect(page.locator("#cost-chart circle.point")).to_have_count(len(held))
    assert _costs(page) == [p["cost"] for p in held]
    bound = job["lower_bound"]
    assert bound is not None and 0 < bound < job["cost"], job
    expect(page.locator("#cost-chart g.lower-bound")).to_have_attribute("data-value", f"{bound:g}")
    within = round(100 * (job["cost"] - bound) / bound)
    expect(page.locator("#cost-gap")).to_have_text(
        f"cost {job['cost']:g}, lower bound {bound:g}: within {within} %")
    expect(page.locator("#cost-chart circle.point.optimal")).to_have_count(0)
    # The stream said so (one read of the job), and the improved plan was read again to show it.
    expect(page.locator("#plan-card h3")).to_contain_text(f"cost {job['cost']:g}")
    job_reads = [r for r in tab.requests if r.endswith(f"/v1/jobs/{large['id']}")]
    plan_reads = [r for r in tab.requests if f"/v1/jobs/{large['id']}/plan" in r]
    assert len(job_reads) == 1 and len(plan_reads) >= 2, tab.requests
    shot(page, "pages-cost-finished.png")

    # 7 blocks: improved, then proven optimal (the lower bound is the cost).
    small = _improving(keyed, SMALL_TASK, 30)
    page.goto(f"{keyed.server.url}/#job={small['id']}")
    expect(card).to_have_attribute("data-state", "optimal", timeout=60_000)
    expect(page.locator("#cost-gap")).to_have_text(f"cost {SMALL_OPTIMAL_COST}: optimal")
    costs = _costs(page)
    assert costs[0] == SMALL_FIRST_COST and costs[-1] == SMALL_OPTIMAL_COST, costs
    assert costs == sorted(costs, reverse=True), costs
    expect(page.locator("#cost-chart circle.point.optimal")).to_have_count(1)
    expect(page.locator("#cost-chart circle.point").last).to_have_class(re.compile("optimal"))
    shot(page, "pages-cost-optimal.png")
    assert not tab.errors, tab.errors


def test_a_domain_without_a_picture_of_its_own_shows_its_state_as_objects_tags_and_relations(
        keyed: Keyed, tab: Tab) -> None:
    expect, page = sync_api.expect, tab.page
    with keyed.server.client(headers={"Authorization": f"Bearer {keyed.key}"}) as http:
        registered = http.post("/v1/domains", json={"pddl": SHELVES_DOMAIN,
                                                    "example_problem": SHELVES_PROBLEMS["p01"]})
        assert registered.status_code == 201, registered.text
    job = _submit(keyed, "crate-shelving")
    _type_key(tab, keyed)
    page.goto(f"{keyed.server.url}/#job={job}")
    expect(page.locator("#job-status")).to_have_text("succeeded")
    state = page.locator("svg.state")
    expect(state.locator("g.object")).to_have_count(3)
    expect(state.locator('g.object[data-name="c1"]')).to_have_attribute("data-type", "crate")
    expect(state.locator('g.object[data-name="s2"] text.tag[data-predicate="empty"]')).to_have_count(1)
    edge = state.locator('g.relation[data-predicate="crate-at"]')
    expect(edge).to_have_attribute("data-to", "s1")
    shot(page, "pages-state-initial.png")
    _last_step(page)
    expect(edge).to_have_attribute("data-to", "s2")
    expect(state.locator('g.object[data-name="s1"] text.tag[data-predicate="empty"]')).to_have_count(1)
    expect(state.locator('g.object[data-name="s2"] text.tag')).to_have_count(0)
    shot(page, "pages-state-final.png")
    assert not tab.errors, tab.errors
