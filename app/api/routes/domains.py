"""``/v1/domains``: the built-in library plus domains registered through the API."""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, Response

from app.api.deps import AdminDep, CallerDep, ResourcesDep, SessionDep
from app.api.errors import PROBLEMS, Conflict, Forbidden, NotFound
from app.api.schemas import DomainCreate, DomainDetail, DomainList, DomainSummary
from app.db import repo
from app.db.errors import DomainExistsError, DomainNotOwnedError
from app.pipeline.domains import resolve_domain
from app.planning import DomainSpec
from app.planning.domains import DomainSpecError, extraction_schema, load_domain, validate_spec
from app.planning.draft import draft_yaml

router = APIRouter(prefix="/v1/domains", tags=["domains"], responses=PROBLEMS)


def _summary(spec: DomainSpec, *, builtin: bool) -> DomainSummary:
    return DomainSummary(id=spec.id, title=spec.title, description=spec.description,
                         planner_config=spec.planner_config, builtin=builtin)


def _detail(spec: DomainSpec, *, builtin: bool) -> DomainDetail:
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


@router.get("/{domain_id}", response_model=DomainDetail)
async def get_domain(domain_id: str, resources: ResourcesDep, session: SessionDep,
                     caller: CallerDep) -> DomainDetail:
    spec = await resolve_domain(session, resources.library, domain_id=domain_id,
                                tenant=caller.tenant)
    if spec is None:
        raise NotFound(f"no domain '{domain_id}'")
    return _detail(spec, builtin=resources.library.is_builtin(spec))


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
    return _detail(spec, builtin=False)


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
