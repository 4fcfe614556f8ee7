"""``/v1/domains``: the built-in library plus domains registered through the API.

A registered domain has versions: ``PUT /v1/domains/{id}`` makes its texts a new one (its ETag,
``"N"``, for ``If-Match``); ``GET`` serves the newest, or ``?version=N``, as JSON or, on
``Accept: application/yaml``, its domain.yaml alone."""

from __future__ import annotations

import asyncio
from typing import Annotated

from fastapi import APIRouter, Header, Query, Response

from app.api.deps import AdminDep, CallerDep, ResourcesDep, SessionDep
from app.api.errors import PROBLEMS, Conflict, Forbidden, NotFound, PreconditionFailed
from app.api.schemas import DomainCreate, DomainDetail, DomainList, DomainSummary, DomainUpdate
from app.db import repo
from app.db.errors import DomainExistsError, DomainNotOwnedError, DomainVersionConflictError
from app.pipeline.domains import resolve_domain_version
from app.planning import DomainSpec
from app.planning.domains import DomainSpecError, extraction_schema, load_domain, validate_spec
from app.planning.draft import draft_yaml

router = APIRouter(prefix="/v1/domains", tags=["domains"], responses=PROBLEMS)

MAX_VERSION = 2**31 - 1
"""The largest version a PostgreSQL INTEGER holds: a larger one is a 422, not a driver error."""
YAML_TYPES = ("application/yaml", "application/x-yaml", "text/yaml", "text/x-yaml")
YAML_MEDIA = "application/yaml"


def _summary(spec: DomainSpec, *, builtin: bool) -> DomainSummary:
    return DomainSummary(id=spec.id, title=spec.title, description=spec.description,
                         planner_config=spec.planner_config, builtin=builtin)


def _wants_yaml(accept: str | None) -> bool:
    """Whether ``Accept`` ranks a YAML type above JSON (a range without ``q`` has q=1; ties go
    to the one listed first; a wildcard is JSON, the default)."""
    best: tuple[float, bool] | None = None
    for item in (accept or "").split(","):
        media, *params = (part.strip() for part in item.split(";"))
        quality = 1.0
        for param in params:
            name, _, value = param.partition("=")
            if name.strip() == "q":
                try:
                    quality = float(value)
                except ValueError:
                    quality = 0.0
        is_yaml = media.lower() in YAML_TYPES
        if quality > 0 and (best is None or quality > best[0]) and (
                is_yaml or media.lower() in ("application/json", "*/*", "application/*")):
            best = (quality, is_yaml)
    return best is not None and best[1]


def _etag(version: int | None) -> dict[str, str]:
    return {} if version is None else {"ETag": f'"{version}"'}


def _if_match(header: str | None) -> int | None:
    """The version an ``If-Match`` names (``"3"``, ``W/"3"`` or ``3``); None for none or ``*``.
    Raises ``PreconditionFailed`` for one that names no version."""
    if header is None or header.strip() == "*":
        return None
    tag = header.strip().removeprefix("W/").strip('"')
    if not (tag.isascii() and tag.isdigit()) or int(tag) > MAX_VERSION:
        raise PreconditionFailed(f"If-Match {header!r} names no version of this domain: send "
                                 'its ETag, e.g. If-Match: "2"')
    return int(tag)


def _detail(spec: DomainSpec, *, builtin: bool, version: int | None = None) -> DomainDetail:
    model, gloss = spec.model, spec.glossary
    return DomainDetail(
        **_summary(spec, builtin=builtin).model_dump(),
        types={t: {"parent": model.types.get(t),
                   "meaning": gloss.types[t].meaning if t in gloss.types else None,
                   "drafted": t in gloss.types and gloss.types[t].drafted}
               for t in model.types if t != "object"},
        predicates={
            name: {"arg_types": [list(a) for a in sig.arg_types],
                   "meaning": gloss.predicates[name].meaning,
                   "templates": list(gloss.predicates[name].templates),
                   "drafted": gloss.predicates[name].drafted}
            for name, sig in model.predicates.items()
        },
        functions={
            name: {"arg_types": [list(a) for a in sig.arg_types],
                   "meaning": gloss.functions[name].meaning,
                   "templates": list(gloss.functions[name].templates),
                   "drafted": gloss.functions[name].drafted}
            for name, sig in model.function_sigs.items() if name in gloss.functions
        },
        actions={name: {"parameters": [[p, list(t)] for p, t in sig.parameters],
                        "template": gloss.actions[name].template,
                        "drafted": gloss.actions[name].drafted}
                 for name, sig in model.actions.items()},
        constants=dict(model.constants),
        extraction_schema=extraction_schema(model),
        example=({"task": spec.example_task, "extraction": spec.example_extraction.to_json()}
                 if spec.has_example else None),
        pddl=spec.pddl_text,
        yaml=spec.yaml_text,
        version=version,
    )


def _domain_yaml(body: DomainCreate) -> str:
    """The yaml to register: the one sent, or one drafted from the PDDL. Raises
    ``DomainSpecError`` (422) where the parts of the body disagree or drafting fails."""
    if body.yaml is None:
        return draft_yaml(body.pddl, domain_id=body.id, example_problem=body.example_problem)
    if body.example_problem is not None:
        raise DomainSpecError("example_problem drafts the worked example of a domain sent "
                              "without yaml; with yaml, write the example into its 'example'")
    return body.yaml


def _another_id(body: DomainCreate, taken: str) -> str:
    """The fix for an id that is taken, in the terms of the body that was sent."""
    where = "the yaml's 'id'" if body.yaml is not None else "'id' in the body"
    return f"set {where} to one that is free, e.g. \"{taken[:60]}-own\""


@router.get("", response_model=DomainList)
async def list_domains(resources: ResourcesDep, session: SessionDep,
                       caller: CallerDep) -> DomainList:
    items = [_summary(s, builtin=True) for s in resources.library]
    for row in await repo.list_domains(session, tenant=caller.tenant):
        spec = load_domain(row.pddl, row.yaml)
        items.append(_summary(spec, builtin=False))
    return DomainList(items=items)


def _new_texts(domain_id: str, current: repo.DomainTexts, body: DomainUpdate) -> DomainSpec:
    """The spec of the new version: the texts sent, the current version's for the one left
    out. Raises ``DomainSpecError`` (422) naming the entry, what is wrong and the fix."""
    pddl = current.pddl if body.pddl is None else body.pddl
    yaml_text = current.yaml if body.yaml is None else body.yaml
    try:
        spec = load_domain(pddl, yaml_text)
    except DomainSpecError as exc:
        if body.yaml is not None:
            raise
        # The kept yaml is the one wrong: say so, and how to get one that fits.
        raise DomainSpecError(
            f"{exc} (the domain.yaml of version {current.version}, kept because the request "
            "sent none, does not fit the new PDDL: send a yaml with it; `duplex domain draft "
            "DOMAIN.pddl` drafts one to start from)") from exc
    if spec.id != domain_id:
        raise DomainSpecError(
            f"domain.yaml: id '{spec.id}' is not this domain's id '{domain_id}': an update "
            f"keeps the id, so write 'id: {domain_id}' (a new id is a new domain: POST it)")
    return spec


@router.get("/{domain_id}", response_model=DomainDetail,
            responses={200: {"content": {YAML_MEDIA: {"schema": {"type": "string"}}},
                             "description": "the domain; on Accept: application/yaml, its "
                             "domain.yaml alone"}})
async def get_domain(
    domain_id: str, resources: ResourcesDep, session: SessionDep, caller: CallerDep,
    version: Annotated[int | None, Query(ge=1, le=MAX_VERSION, description=(
        "a registered domain's earlier version (a job's domain_version); default the newest"))
    ] = None,
    accept: Annotated[str | None, Header(include_in_schema=False)] = None,
) -> DomainDetail | Response:
    found = await resolve_domain_version(session, resources.library, domain_id=domain_id,
                                         tenant=caller.tenant, version=version)
    if found is None:
        raise NotFound(f"no domain '{domain_id}'" if version is None
                       else f"no version {version} of a registered domain '{domain_id}'")
    headers = {**_etag(found.version), "Vary": "Accept"}
    if _wants_yaml(accept):
        return Response(found.spec.yaml_text, media_type=YAML_MEDIA, headers=headers)
    detail = _detail(found.spec, builtin=found.version is None, version=found.version)
    return Response(detail.model_dump_json(), media_type="application/json", headers=headers)


@router.put("/{domain_id}", response_model=DomainDetail,
            responses={409: {"description": "a built-in domain, or a concurrent update"},
                       412: {"description": "If-Match names another version than the newest"}})
async def update_domain(
    domain_id: str, body: DomainUpdate, resources: ResourcesDep, session: SessionDep,
    caller: AdminDep, response: Response,
    if_match: Annotated[str | None, Header(description=(
        'the ETag ("N") of the version the change was made on; another newest version is '
        "a 412"))] = None,
) -> DomainDetail:
    """Make the texts sent a new version of a registered domain of the caller's tenant (or one
    it shared); new jobs plan with it, jobs planned before keep theirs."""
    if resources.library.by_id(domain_id) is not None:
        raise Conflict(f"'{domain_id}' is a built-in domain: it ships with the service and "
                       "cannot be changed; register your own copy under another id (POST "
                       f"/v1/domains, e.g. `duplex domain add domain.pddl domain.yaml --id "
                       f"my-{domain_id}`) and change that")
    expected = _if_match(if_match)
    current = await repo.get_domain_texts(session, domain_id=domain_id, tenant=caller.tenant)
    if current is None:
        raise NotFound(f"no registered domain '{domain_id}'")
    if expected is not None and expected != current.version:
        raise PreconditionFailed(f"domain '{domain_id}' is at version {current.version}, not "
                                 f"{expected}: read it again (GET) and make the change on it")
    spec = _new_texts(domain_id, current, body)
    response.headers.update(_etag(current.version))
    if (spec.pddl_text, spec.yaml_text) == (current.pddl, current.yaml):
        return _detail(spec, builtin=False, version=current.version)  # no change, no version
    # The same validation as at registration: the worked example must pass Level 1 and solve.
    await asyncio.to_thread(validate_spec, spec)
    try:
        made = await repo.add_domain_version(
            session, domain_id=domain_id, tenant=caller.tenant, title=spec.title,
            pddl=spec.pddl_text, yaml=spec.yaml_text, expected_version=current.version,
            created_by=caller.tenant)
        await session.commit()
    except DomainNotOwnedError as exc:
        raise Forbidden(str(exc)) from exc
    except DomainVersionConflictError as exc:
        raise (PreconditionFailed if expected is not None else Conflict)(str(exc)) from exc
    if made is None:
        raise NotFound(f"no registered domain '{domain_id}'")
    response.headers.update(_etag(made.version))
    return _detail(spec, builtin=False, version=made.version)


@router.post("", status_code=201, response_model=DomainDetail)
async def register_domain(body: DomainCreate, resources: ResourcesDep, session: SessionDep,
                          caller: AdminDep, response: Response) -> DomainDetail:
    # Drafting reads each template back with the offline reader: milliseconds per predicate.
    yaml_text = await asyncio.to_thread(_domain_yaml, body)
    spec = load_domain(body.pddl, yaml_text)
    if body.id is not None and spec.id != body.id:
        raise DomainSpecError(f"'id' says '{body.id}' but the yaml's id is '{spec.id}'; make "
                              "them agree or leave 'id' out")
    if resources.library.by_id(spec.id) is not None:
        raise Conflict(f"'{spec.id}' is the id of a built-in domain; register yours under "
                       f"another id: {_another_id(body, spec.id)}", extra={"domain_id": spec.id})
    # The same validation as the built-ins: the worked example must pass Level 1 and solve.
    await asyncio.to_thread(validate_spec, spec)
    try:
        await repo.add_domain(session, domain_id=spec.id, title=spec.title, pddl=body.pddl,
                              yaml=yaml_text, tenant=None if body.public else caller.tenant,
                              created_by=caller.tenant)
        await session.commit()
    except DomainExistsError as exc:
        raise Conflict(f"your tenant already has a domain '{spec.id}' (or shares one of that "
                       f"id); register this one under another id: {_another_id(body, spec.id)}"
                       f", or DELETE /v1/domains/{spec.id} first",
                       extra={"domain_id": spec.id}) from exc
    response.headers["Location"] = f"/v1/domains/{spec.id}"
    response.headers.update(_etag(1))
    return _detail(spec, builtin=False, version=1)


@router.delete("/{domain_id}", status_code=204)
async def delete_domain(domain_id: str, resources: ResourcesDep, session: SessionDep,
                        caller: AdminDep) -> Response:
    if resources.library.by_id(domain_id) is not None:
        raise Conflict(f"'{domain_id}' is a built-in domain and cannot be deleted")
    try:
        deleted = await repo.delete_domain(session, domain_id=domain_id, tenant=caller.tenant)
    except DomainNotOwnedError as exc:
        raise Forbidden(str(exc)) from exc
    if not deleted:
        raise NotFound(f"no registered domain '{domain_id}'")
    await session.commit()
    # No body at all: a 204 with one ("null") breaks the HTTP/1.1 connection it is sent on.
    return Response(status_code=204)
