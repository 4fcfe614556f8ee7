"""A registered domain refined like code (issue 26, item 2): ``GET /v1/domains/{id}`` serves its
domain.yaml (alone on ``Accept: application/yaml``), ``PUT`` makes the texts sent a new version
(``If-Match`` on its ETag), and a job keeps the version it was planned with: its plan export and
its replans use that one, not a newer one. Over real HTTP against a real ``duplex serve``, on
SQLite and PostgreSQL."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from conftest import ROOT
from support.api import assert_problem, backend_params, module_client
from support.tasks import LAMPS_DOMAIN, LAMPS_TASK, LAMPS_YAML

# Each registration and each new version solves its worked example.
pytestmark = pytest.mark.timeout(300)

FLIP_PDDL = LAMPS_DOMAIN.replace("switch-on", "flip-on")
FLIP_YAML = LAMPS_YAML.replace("switch-on", "flip-on").replace("title: Lamps", "title: Flip lamps")
"""The lamps' second version: its one action is named flip-on."""


@pytest.fixture(scope="module", params=backend_params())
def client(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[httpx.Client]:
    yield from module_client(request, tmp_path_factory, "versions")


@pytest.fixture
def lamps(client: httpx.Client) -> Iterator[dict[str, Any]]:
    created = client.post("/v1/domains", json={"pddl": LAMPS_DOMAIN, "yaml": LAMPS_YAML})
    assert created.status_code == 201, created.text
    yield created.json()
    assert client.delete("/v1/domains/lamps").status_code == 204


def _plan(client: httpx.Client, domain: str = "lamps", task: str = LAMPS_TASK) -> dict[str, Any]:
    planned = client.post("/v1/plans", json={"domain": domain, "task": task})
    assert planned.status_code == 200, planned.text
    job: dict[str, Any] = planned.json()
    assert job["status"] == "succeeded", job
    return job


def _put(client: httpx.Client, body: dict[str, Any], domain: str = "lamps",
         **headers: str) -> httpx.Response:
    return client.put(f"/v1/domains/{domain}", json=body, headers=headers)


def test_a_put_makes_a_new_version_and_an_old_job_keeps_its_own(
        client: httpx.Client, lamps: dict[str, Any]) -> None:
    assert lamps["version"] == 1
    assert client.get("/v1/domains/lamps").headers["etag"] == '"1"'
    first = _plan(client)
    assert first["domain_version"] == 1 and first["plan"][0].startswith("(switch-on ")

    updated = _put(client, {"pddl": FLIP_PDDL, "yaml": FLIP_YAML}, **{"If-Match": '"1"'})
    assert updated.status_code == 200, updated.text
    assert updated.headers["etag"] == '"2"'
    assert updated.json()["version"] == 2 and updated.json()["title"] == "Flip lamps"
    assert list(updated.json()["actions"]) == ["flip-on"]
    second = _plan(client)
    assert second["domain_version"] == 2 and second["plan"][0].startswith("(flip-on ")

    # The old job is shown, exported and replanned on version 1. Before: its plan export was a
    # 409 "does not run on the domain as it is registered now", and a replan used flip-on.
    job = client.get(f"/v1/jobs/{first['id']}").raise_for_status().json()
    assert job["domain_version"] == 1
    exported = client.get(f"/v1/jobs/{first['id']}/plan", params={"format": "pddl"})
    assert exported.status_code == 200, exported.text
    assert "(switch-on l1)" in exported.text
    replanned = client.post(f"/v1/jobs/{first['id']}/progress",
                            json={"step": 1, "status": "failed"})
    assert replanned.status_code == 200, replanned.text
    assert replanned.json()["replanned"] is True
    assert all(step.startswith("(switch-on ") for step in replanned.json()["job"]["plan"])
    assert client.get(f"/v1/jobs/{second['id']}/plan", params={"format": "pddl"}).text.count(
        "(flip-on ") == 2

    # Each version stays readable; the newest is the default.
    old = client.get("/v1/domains/lamps", params={"version": 1}).raise_for_status()
    assert old.json()["version"] == 1 and old.json()["yaml"] == LAMPS_YAML
    assert old.headers["etag"] == '"1"'
    assert client.get("/v1/domains/lamps").json()["yaml"] == FLIP_YAML
    assert_problem(client.get("/v1/domains/lamps", params={"version": 3}), 404, "not_found")
    # Past a PostgreSQL INTEGER: refused at the edge, never sent to the driver (a 500).
    assert_problem(client.get("/v1/domains/lamps", params={"version": 2**31}), 422,
                   "validation_error")


def test_if_match_and_an_unchanged_put(client: httpx.Client, lamps: dict[str, Any]) -> None:
    assert _put(client, {"yaml": LAMPS_YAML.replace("a lamp with a switch", "a lamp")},
                **{"If-Match": '"1"'}).status_code == 200
    stale = assert_problem(_put(client, {"yaml": LAMPS_YAML}, **{"If-Match": '"1"'}),
                           412, "precondition_failed")
    assert "at version 2, not 1" in stale["detail"]
    assert_problem(_put(client, {"yaml": LAMPS_YAML}, **{"If-Match": "latest"}),
                   412, "precondition_failed")
    # The same texts again make no version: a PUT repeated is the same PUT.
    same = client.get("/v1/domains/lamps").json()
    again = _put(client, {"pddl": same["pddl"], "yaml": same["yaml"]}, **{"If-Match": 'W/"2"'})
    assert again.status_code == 200 and again.json()["version"] == 2, again.text
    # Without If-Match the newest version is changed, whichever it is.
    assert _put(client, {"yaml": LAMPS_YAML}).json()["version"] == 3


def test_the_glossary_is_served_as_yaml(client: httpx.Client, lamps: dict[str, Any]) -> None:
    served = client.get("/v1/domains/lamps", headers={"Accept": "application/yaml"})
    assert served.status_code == 200
    assert served.headers["content-type"].startswith("application/yaml")
    assert served.text == LAMPS_YAML and served.headers["etag"] == '"1"'
    assert "accept" in served.headers["vary"].lower()
    # JSON stays the default, and wins where the client ranks it higher.
    for accept in ("*/*", "application/json", "application/yaml;q=0.5, application/json"):
        answer = client.get("/v1/domains/lamps", headers={"Accept": accept})
        assert answer.headers["content-type"].startswith("application/json"), accept
        assert answer.json()["yaml"] == LAMPS_YAML
    builtin = client.get("/v1/domains/blocksworld", headers={"Accept": "text/yaml"})
    assert builtin.text == (ROOT / "domains" / "blocksworld" / "domain.yaml").read_text()
    assert "etag" not in builtin.headers  # a built-in has no version
    assert client.get("/v1/domains/blocksworld").json()["version"] is None


def test_a_drafted_glossary_round_trips_through_get_and_put(client: httpx.Client) -> None:
    created = client.post("/v1/domains", json={"pddl": LAMPS_DOMAIN, "id": "drafted-lamps"})
    assert created.status_code == 201, created.text
    text = client.get("/v1/domains/drafted-lamps", headers={"Accept": "application/yaml"}).text
    assert "drafted: true" in text
    # Refined by hand: the entry loses its mark, the others keep theirs.
    refined = text.replace("{0} is lit", "{0} glows")
    lit = refined.index("  lit:")
    marked = refined.index("drafted: true", lit)
    refined = refined[:marked] + "drafted: false" + refined[marked + len("drafted: true"):]
    updated = _put(client, {"yaml": refined}, "drafted-lamps")
    assert updated.status_code == 200, updated.text
    predicates = updated.json()["predicates"]
    assert predicates["lit"]["templates"][0] == "{0} glows" and not predicates["lit"]["drafted"]
    assert predicates["dark"]["drafted"] is True
    job = _plan(client, "drafted-lamps", "l1 is dark. Your goal is that l1 glows.")
    assert job["plan"] == ["(switch-on l1)"] and job["domain_version"] == 2
    assert client.delete("/v1/domains/drafted-lamps").status_code == 204


WORDS_PDDL = """(define (domain switches)
  (:requirements :strips)
  (:predicates (on ?x) (off ?x) (yes ?x) (no ?x) (null ?x))
  (:action press
    :parameters (?x)
    :precondition (off ?x)
    :effect (and (on ?x) (not (off ?x)))))
"""
WORDS_YAML = """id: switches
title: Switches
description: Switches whose predicates are YAML 1.1 words.
types: {}
predicates:
  on:
    meaning: "{0} is on"
    templates: ["{0} is on"]
  off:
    meaning: "{0} is off"
    templates: ["{0} is off"]
  yes:
    meaning: "{0} says yes"
    templates: ["{0} says yes"]
  no:
    meaning: "{0} says no"
    templates: ["{0} says no"]
  null:
    meaning: "{0} says nothing"
    templates: ["{0} says nothing"]
actions:
  press:
    meaning: press a switch
    template: "press {0}"
"""


def test_yaml_words_are_predicate_names_through_put(client: httpx.Client) -> None:
    created = client.post("/v1/domains", json={"pddl": WORDS_PDDL})
    assert created.status_code == 201, created.text
    # Unquoted keys: YAML 1.1 would read them as True, False and None.
    updated = _put(client, {"yaml": WORDS_YAML}, "switches")
    assert updated.status_code == 200, updated.text
    predicates = updated.json()["predicates"]
    assert set(predicates) == {"on", "off", "yes", "no", "null"}
    assert predicates["null"]["templates"] == ["{0} says nothing"]
    job = _plan(client, "switches", "s1 is off. s1 says yes. Your goal is that s1 is on.")
    assert job["plan"] == ["(press s1)"] and job["domain_version"] == 2
    assert client.delete("/v1/domains/switches").status_code == 204


def test_refusals_say_what_is_wrong_and_the_fix(client: httpx.Client,
                                                lamps: dict[str, Any]) -> None:
    builtin = assert_problem(_put(client, {"yaml": LAMPS_YAML}, "blocksworld"), 409, "conflict")
    assert "built-in" in builtin["detail"] and "--id my-blocksworld" in builtin["detail"]
    assert_problem(_put(client, {"yaml": LAMPS_YAML}, "no-such"), 404, "not_found")
    empty = assert_problem(_put(client, {}), 422, "validation_error")
    assert "send 'pddl', 'yaml' or both" in str(empty["errors"])
    renamed = assert_problem(_put(client, {"yaml": LAMPS_YAML.replace("id: lamps", "id: bulbs")}),
                             422, "invalid_domain")
    assert "write 'id: lamps'" in renamed["detail"]
    # The PDDL alone, renaming the action: the kept yaml glosses the old name.
    kept = assert_problem(_put(client, {"pddl": FLIP_PDDL}), 422, "invalid_domain")
    assert "actions not glossed: flip-on" in kept["detail"]
    assert "the domain.yaml of version 1, kept" in kept["detail"]
    assert "duplex domain draft" in kept["detail"]
    template = assert_problem(_put(client, {"yaml": LAMPS_YAML.replace(
        'template: "switch on {0}"', 'template: "switch on"')}), 422, "invalid_domain")
    assert "action 'switch-on' template 'switch on' does not name {0} (?l)" in template["detail"]
    assert "e.g. 'switch on with {0}'" in template["detail"]
    unsolvable = assert_problem(_put(client, {"yaml": LAMPS_YAML.replace(
        "init: [{predicate: dark, args: [l1]}]", "init: []")}), 422, "invalid_domain")
    assert "worked example does not solve" in unsolvable["detail"]
    # Nothing refused made a version.
    assert client.get("/v1/domains/lamps").json()["version"] == 1
