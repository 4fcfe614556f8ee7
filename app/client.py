"""Python client for the DUPLEX API, sync and async, over httpx.

    from app.client import DuplexClient
    with DuplexClient("http://127.0.0.1:8000", api_key="dpx_...") as duplex:
        job = duplex.plan("blocksworld", "You have 3 blocks. ...", wait=60)
        print(job["status"], job["plan_words"])

``plan(..., wait=S)`` returns as soon as the fast system answers; when it queued the job for the
slow system, the client polls the job (with ``If-None-Match``, so unchanged polls cost a 304)
until it is final or ``wait`` seconds have passed.

``plan_export(job_id, format="json"|"pddl"|"bt", checks=False)`` returns a succeeded job's plan:
the structured plan (a dict) for ``json``, the text of an IPC plan file for ``pddl``, and
BehaviorTree.CPP v4 XML for ``bt`` (``checks=True``: with its precondition checks).

Domains: ``add_domain(pddl, yaml=None, id=..., example_problem=..., public=...)`` registers one
(without ``yaml`` the service drafts the glossary); ``domain_yaml(id)`` is its domain.yaml as
text, to edit; ``update_domain(id, pddl=..., yaml=..., if_match=N)`` makes a new version (the
detail's ``version``; ``if_match`` refuses with 412 when the newest is another);
``domain(id, version=N)`` reads an earlier version.

A webhook receiver checks a delivery with ``verify_webhook(secret, body, headers)``.
"""

from __future__ import annotations

import asyncio
import time
from types import TracebackType
from typing import Any

import httpx

from app.webhooks.signature import verify_webhook

__all__ = ["AsyncDuplexClient", "DuplexClient", "DuplexError", "verify_webhook"]

FINAL = frozenset({"succeeded", "failed", "cancelled"})
PLAN_FORMATS = ("json", "pddl", "bt")
"""The plan formats the server exports (``PlanFormat``'s values; a test pins the two together)."""
POLL_S = 0.5


class DuplexError(Exception):
    """The API answered with an error (a problem-details body)."""

    def __init__(self, status: int, problem: dict[str, Any]) -> None:
        self.status = status
        self.problem = problem
        self.code = str(problem.get("code", "error"))
        super().__init__(f"{status} {self.code}: {problem.get('detail', '')}")


def _check_raw(response: httpx.Response) -> httpx.Response:
    if response.status_code >= 400:
        try:
            body = response.json()
        except ValueError:
            body = {"detail": response.text[:500]}
        raise DuplexError(response.status_code, body if isinstance(body, dict) else {})
    return response


def _check(response: httpx.Response) -> Any:
    _check_raw(response)
    if response.status_code == 204:
        return None
    return response.json()


def _job_state(response: httpx.Response, etag: str | None) -> tuple[dict[str, Any] | None, str | None]:
    """A job's body and ETag, or None when the server answers 304 (unchanged since etag)."""
    if response.status_code == 304:
        return None, etag
    body = _check(response)
    if not isinstance(body, dict):
        raise DuplexError(response.status_code, {"detail": "the job's body is not a JSON object"})
    return body, response.headers.get("ETag")


def _first_state(job: dict[str, Any] | None) -> dict[str, Any]:
    """A first read sends no If-None-Match, so a 304 to it is the server's error."""
    if job is None:
        raise DuplexError(304, {"detail": "304 Not Modified to a request without If-None-Match"})
    return job


def _headers(api_key: str | None) -> dict[str, str]:
    return {"Authorization": f"Bearer {api_key}"} if api_key else {}


def _plan_body(domain: str, task: str, observation: Any, time_limit: float | None,
               webhook_url: str | None) -> dict[str, Any]:
    options: dict[str, Any] = {}
    if time_limit is not None:
        options["time_limit"] = time_limit
    if webhook_url is not None:
        options["webhook_url"] = webhook_url
    body: dict[str, Any] = {"domain": domain, "task": task, "options": options}
    if observation is not None:
        body["observation"] = observation
    return body


def _problem_body(domain: str | None, domain_pddl: str | None, problem_pddl: str
                  ) -> dict[str, Any]:
    body: dict[str, Any] = {"problem_pddl": problem_pddl}
    if domain_pddl is not None:
        body["domain_pddl"] = domain_pddl
    else:
        body["domain"] = domain
    return body


def _plan_params(format: str, checks: bool) -> dict[str, str]:
    name = format.strip().lower()
    if name not in PLAN_FORMATS:
        raise ValueError(f"unknown plan format {format!r}; known: {', '.join(PLAN_FORMATS)}")
    return {"format": name, **({"checks": "true"} if checks and name == "bt" else {})}


def _exported(response: httpx.Response) -> dict[str, Any] | str:
    body = _check_raw(response)
    if body.headers.get("content-type", "").startswith("application/json"):
        data: dict[str, Any] = body.json()
        return data
    return body.text


YAML_MEDIA = "application/yaml"


def _domain_body(pddl: str, yaml: str | None, domain_id: str | None,
                 example_problem: str | None, public: bool) -> dict[str, Any]:
    body: dict[str, Any] = {"pddl": pddl, "public": public}
    for name, value in (("yaml", yaml), ("id", domain_id), ("example_problem", example_problem)):
        if value is not None:
            body[name] = value
    return body


def _update_body(pddl: str | None, yaml: str | None) -> dict[str, Any]:
    return {name: value for name, value in (("pddl", pddl), ("yaml", yaml)) if value is not None}


def _if_match(version: int | None) -> dict[str, str]:
    return {} if version is None else {"If-Match": f'"{version}"'}


def _version(version: int | None) -> dict[str, int]:
    return {} if version is None else {"version": version}


def _progress_body(step: int, status: str, observation: Any) -> dict[str, Any]:
    body: dict[str, Any] = {"step": step, "status": status}
    if observation is not None:
        body["observation"] = observation
    return body


def _solve_body(domain: str | None, domain_pddl: str | None, problem_pddl: str,
                config: str | None, time_limit: float | None, quality: str | None
                ) -> dict[str, Any]:
    body = _problem_body(domain, domain_pddl, problem_pddl)
    if config:
        body["config"] = config
    if time_limit:
        body["time_limit"] = time_limit
    if quality:
        body["quality"] = quality
    return body


class DuplexClient:
    """Synchronous client."""

    def __init__(self, base_url: str, api_key: str | None = None, *, timeout: float = 120.0,
                 transport: httpx.BaseTransport | None = None) -> None:
        self._http = httpx.Client(base_url=base_url, headers=_headers(api_key), timeout=timeout,
                                  transport=transport)

    def __enter__(self) -> DuplexClient:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def plan(self, domain: str, task: str, *, observation: Any = None, wait: float = 0.0,
             time_limit: float | None = None, webhook_url: str | None = None,
             idempotency_key: str | None = None) -> dict[str, Any]:
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else {}
        job: dict[str, Any] = _check(self._http.post(
            "/v1/plans", json=_plan_body(domain, task, observation, time_limit, webhook_url),
            headers=headers))
        if job["status"] in FINAL or wait <= 0:
            return job
        return self.wait(job["id"], timeout=wait)

    def wait(self, job_id: str, *, timeout: float) -> dict[str, Any]:
        """Poll the job until it is final or ``timeout`` passes; return its last state."""
        deadline = time.monotonic() + timeout
        first, tag = self._get_job(job_id, None)
        job = _first_state(first)
        while job["status"] not in FINAL and time.monotonic() < deadline:
            time.sleep(POLL_S)
            fresh, tag = self._get_job(job_id, tag)
            job = fresh or job
        return job

    def _get_job(self, job_id: str, etag: str | None) -> tuple[dict[str, Any] | None, str | None]:
        headers = {"If-None-Match": etag} if etag else {}
        return _job_state(self._http.get(f"/v1/jobs/{job_id}", headers=headers), etag)

    def get_job(self, job_id: str) -> dict[str, Any]:
        job, _ = self._get_job(job_id, None)
        return _first_state(job)

    def attempts(self, job_id: str) -> list[dict[str, Any]]:
        items: list[dict[str, Any]] = _check(self._http.get(f"/v1/jobs/{job_id}/attempts"))["items"]
        return items

    def cancel(self, job_id: str) -> dict[str, Any]:
        result: dict[str, Any] = _check(self._http.delete(f"/v1/jobs/{job_id}"))
        return result

    def plan_export(self, job_id: str, *, format: str = "json", checks: bool = False
                    ) -> dict[str, Any] | str:
        """The succeeded job's plan in ``format``: a dict for ``json``, text for ``pddl`` and
        ``bt``. ``DuplexError`` 409 (``conflict``) while the job has no plan;
        ``app.planning.export.UnknownPlanFormatError`` for an unknown format, before any
        request. A method of its own, not a ``plan(format=)``: ``plan`` submits a task."""
        return _exported(self._http.get(f"/v1/jobs/{job_id}/plan",
                                        params=_plan_params(format, checks)))

    def report_progress(self, job_id: str, step: int, status: str = "done", *,
                        observation: Any = None) -> dict[str, Any]:
        """Report step ``step`` (1-based) of the job's plan as ``done`` or ``failed``, with the
        observed state (extraction-format facts or a scene graph). Returns what the service did
        (``replanned``, ``repeated``, ``missing``, ``unexpected`` and the ``job``, whose plan is
        the new one after a replan)."""
        result: dict[str, Any] = _check(self._http.post(
            f"/v1/jobs/{job_id}/progress", json=_progress_body(step, status, observation)))
        return result

    def solve(self, problem_pddl: str, *, domain: str | None = None,
              domain_pddl: str | None = None, config: str | None = None,
              time_limit: float | None = None,
              quality: str | None = None) -> dict[str, Any]:
        body = _solve_body(domain, domain_pddl, problem_pddl, config, time_limit, quality)
        result: dict[str, Any] = _check(self._http.post("/v1/solve", json=body))
        return result

    def validate(self, problem_pddl: str, plan: list[str] | str, *, domain: str | None = None,
                 domain_pddl: str | None = None) -> dict[str, Any]:
        body = {**_problem_body(domain, domain_pddl, problem_pddl), "plan": plan}
        result: dict[str, Any] = _check(self._http.post("/v1/validate", json=body))
        return result

    def domains(self) -> list[dict[str, Any]]:
        items: list[dict[str, Any]] = _check(self._http.get("/v1/domains"))["items"]
        return items

    def domain(self, domain_id: str, *, version: int | None = None) -> dict[str, Any]:
        """The domain's detail: its newest version, or ``version`` of a registered one."""
        result: dict[str, Any] = _check(self._http.get(f"/v1/domains/{domain_id}",
                                                       params=_version(version)))
        return result

    def domain_yaml(self, domain_id: str, *, version: int | None = None) -> str:
        """The domain's domain.yaml, as text (drafted entries say ``drafted: true``)."""
        return _check_raw(self._http.get(f"/v1/domains/{domain_id}", params=_version(version),
                                         headers={"Accept": YAML_MEDIA})).text

    def add_domain(self, pddl: str, yaml: str | None = None, *, id: str | None = None,
                   example_problem: str | None = None, public: bool = False) -> dict[str, Any]:
        """Register a domain; without ``yaml`` the service drafts its glossary."""
        result: dict[str, Any] = _check(self._http.post(
            "/v1/domains", json=_domain_body(pddl, yaml, id, example_problem, public)))
        return result

    def update_domain(self, domain_id: str, *, pddl: str | None = None, yaml: str | None = None,
                      if_match: int | None = None) -> dict[str, Any]:
        """Make the texts given a new version of a registered domain (the current version's
        for the one left out); ``if_match``: only if its newest version is that one (412)."""
        result: dict[str, Any] = _check(self._http.put(
            f"/v1/domains/{domain_id}", json=_update_body(pddl, yaml),
            headers=_if_match(if_match)))
        return result


class AsyncDuplexClient:
    """Asynchronous client, same methods as ``DuplexClient``."""

    def __init__(self, base_url: str, api_key: str | None = None, *, timeout: float = 120.0,
                 transport: httpx.AsyncBaseTransport | None = None) -> None:
        self._http = httpx.AsyncClient(base_url=base_url, headers=_headers(api_key),
                                       timeout=timeout, transport=transport)

    async def __aenter__(self) -> AsyncDuplexClient:
        return self

    async def __aexit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                        tb: TracebackType | None) -> None:
        await self.close()

    async def close(self) -> None:
        await self._http.aclose()

    async def plan(self, domain: str, task: str, *, observation: Any = None, wait: float = 0.0,
                   time_limit: float | None = None, webhook_url: str | None = None,
                   idempotency_key: str | None = None) -> dict[str, Any]:
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else {}
        job: dict[str, Any] = _check(await self._http.post(
            "/v1/plans", json=_plan_body(domain, task, observation, time_limit, webhook_url),
            headers=headers))
        if job["status"] in FINAL or wait <= 0:
            return job
        return await self.wait(job["id"], timeout=wait)

    async def wait(self, job_id: str, *, timeout: float) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        first, tag = await self._get_job(job_id, None)
        job = _first_state(first)
        while job["status"] not in FINAL and time.monotonic() < deadline:
            await asyncio.sleep(POLL_S)
            fresh, tag = await self._get_job(job_id, tag)
            job = fresh or job
        return job

    async def _get_job(self, job_id: str, etag: str | None) -> tuple[dict[str, Any] | None, str | None]:
        headers = {"If-None-Match": etag} if etag else {}
        return _job_state(await self._http.get(f"/v1/jobs/{job_id}", headers=headers), etag)

    async def get_job(self, job_id: str) -> dict[str, Any]:
        job, _ = await self._get_job(job_id, None)
        return _first_state(job)

    async def attempts(self, job_id: str) -> list[dict[str, Any]]:
        body = _check(await self._http.get(f"/v1/jobs/{job_id}/attempts"))
        items: list[dict[str, Any]] = body["items"]
        return items

    async def cancel(self, job_id: str) -> dict[str, Any]:
        result: dict[str, Any] = _check(await self._http.delete(f"/v1/jobs/{job_id}"))
        return result

    async def plan_export(self, job_id: str, *, format: str = "json", checks: bool = False
                          ) -> dict[str, Any] | str:
        return _exported(await self._http.get(f"/v1/jobs/{job_id}/plan",
                                              params=_plan_params(format, checks)))

    async def report_progress(self, job_id: str, step: int, status: str = "done", *,
                              observation: Any = None) -> dict[str, Any]:
        result: dict[str, Any] = _check(await self._http.post(
            f"/v1/jobs/{job_id}/progress", json=_progress_body(step, status, observation)))
        return result

    async def solve(self, problem_pddl: str, *, domain: str | None = None,
                    domain_pddl: str | None = None, config: str | None = None,
                    time_limit: float | None = None,
                    quality: str | None = None) -> dict[str, Any]:
        body = _solve_body(domain, domain_pddl, problem_pddl, config, time_limit, quality)
        result: dict[str, Any] = _check(await self._http.post("/v1/solve", json=body))
        return result

    async def validate(self, problem_pddl: str, plan: list[str] | str, *,
                       domain: str | None = None, domain_pddl: str | None = None
                       ) -> dict[str, Any]:
        body = {**_problem_body(domain, domain_pddl, problem_pddl), "plan": plan}
        result: dict[str, Any] = _check(await self._http.post("/v1/validate", json=body))
        return result

    async def domains(self) -> list[dict[str, Any]]:
        items: list[dict[str, Any]] = _check(await self._http.get("/v1/domains"))["items"]
        return items

    async def domain(self, domain_id: str, *, version: int | None = None) -> dict[str, Any]:
        result: dict[str, Any] = _check(await self._http.get(f"/v1/domains/{domain_id}",
                                                             params=_version(version)))
        return result

    async def domain_yaml(self, domain_id: str, *, version: int | None = None) -> str:
        return _check_raw(await self._http.get(
            f"/v1/domains/{domain_id}", params=_version(version),
            headers={"Accept": YAML_MEDIA})).text

    async def add_domain(self, pddl: str, yaml: str | None = None, *, id: str | None = None,
                         example_problem: str | None = None, public: bool = False
                         ) -> dict[str, Any]:
        result: dict[str, Any] = _check(await self._http.post(
            "/v1/domains", json=_domain_body(pddl, yaml, id, example_problem, public)))
        return result

    async def update_domain(self, domain_id: str, *, pddl: str | None = None,
                            yaml: str | None = None, if_match: int | None = None
                            ) -> dict[str, Any]:
        result: dict[str, Any] = _check(await self._http.put(
            f"/v1/domains/{domain_id}", json=_update_body(pddl, yaml),
            headers=_if_match(if_match)))
        return result
