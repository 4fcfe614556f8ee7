"""Request and response bodies of the HTTP API (pydantic, at the edge only)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, HttpUrl, field_validator, model_validator

from app.api.text_checks import MAX_OBSERVATION_DEPTH, Strict, shallow_observation
from app.db.enums import AttemptOutcome, JobStatus, System
from app.outcomes import ExecutionState, Extractor, FailureReason, RoundKind
from app.planning.export import PLAN_JSON_SCHEMA
from app.planning.improve import PlanQuality
from app.planning.quality import Quality

MAX_PDDL = 1_000_000


class PlanOptions(Strict):
    wait: float = Field(default=0.0, ge=0, le=600,
                        description="seconds to wait for the slow system (capped by the server)")
    time_limit: float | None = Field(default=None, gt=0, le=600,
                                     description="fast-path planner seconds (capped)")
    webhook_url: HttpUrl | None = Field(
        default=None, description="notified when the job ends; a public http(s) address "
        "without credentials (the server may allow private ones)")

    # Lax for this field only: strict mode takes only PlanQuality instances, never JSON's string.
    quality: PlanQuality | None = Field(
        default=None, strict=False, description="first: the first valid plan only; improve "
        "(the server's default unless the domain says): answer the first plan, then search on "
        "in the background for cheaper ones within quality_budget_s; optimal: as improve, with "
        "most of the budget for an optimal search that can prove the plan optimal")
    quality_budget_s: float | None = Field(
        default=None, gt=0, le=3600, description="wall seconds for the background improvement "
        "(capped by the server; default: the domain's, else the server's)")


class PlanRequest(Strict):
    domain: str = Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_-]*$")
    task: str = Field(min_length=1, description="the task in plain language")
    observation: str | dict[str, Any] | None = Field(
        default=None, description="text, extraction-format facts, or a scene graph "
        f"(at most {MAX_OBSERVATION_DEPTH} levels of nesting)")
    options: PlanOptions = Field(default_factory=PlanOptions)

    _shallow = field_validator("observation")(shallow_observation)


class SolveRequest(Strict):
    domain: str | None = Field(default=None, max_length=64)
    domain_pddl: str | None = Field(default=None, max_length=MAX_PDDL)
    problem_pddl: str = Field(min_length=1, max_length=MAX_PDDL)
    config: str | None = Field(default=None, max_length=64)
    time_limit: float | None = Field(default=None, gt=0, le=600, description=(
        "seconds (capped by the server) for the wait for a planner slot and the planner, "
        "translate and search; a timeout's message names the phase that ran out. The check "
        "of the PDDL text runs beside the planner but is not bounded by this limit: on a very "
        "large task (tens of thousands of objects) it can delay the answer past it"))
    # Lax for this field only: strict mode takes only Quality instances, never JSON's string.
    quality: Quality = Field(
        default=Quality.FIRST, strict=False, description="first: the config's first plan; optimal: an "
        "optimal plan when one is proven within the time limit, else the first plan (with a "
        "lower bound when the optimal search reached one)")
    structured: bool = Field(default=False, description="add the plan step by step "
                             "(``structured_plan``, as ``GET /v1/jobs/{id}/plan`` serves it)")


# --- responses: each field in the order the body has it; "emitted as null" is a value here, never
# a missing key (no ``exclude_none`` anywhere).


class Suggestion(BaseModel):
    add: str = Field(description="a fact, in PDDL: (clean shot2)")


class DiagnosticOut(BaseModel):
    """A finding of the checks (Level 1 to 3) about an extraction, a problem or a plan."""

    level: int
    code: str
    severity: str
    message: str
    subject: Any = Field(description="what it is about: names, or a fact")
    suggest: list[Suggestion] | None = Field(
        default=None, exclude_if=lambda value: value is None,
        description="initial facts whose addition would make the goal reachable (Level 3 root "
                    "causes); absent when there are none")


class JobLinks(BaseModel):
    self: str
    attempts: str
    events: str
    plan: str | None = Field(description="the plan as JSON, PDDL or a behaviour tree; null "
                             "until the job succeeded")


class ProgressRecordOut(BaseModel):
    """The last execution report of a job (``POST /v1/jobs/{id}/progress``)."""

    step: int
    status: Literal["done", "failed"]
    at: str = Field(description="when the report was taken")
    replanned: bool = Field(description="whether it started a replan attempt")
    outcome: ExecutionState = Field(description=(
        "on_plan: the world is as the plan expects; replanned: a plan from the observed state "
        "replaced the job's plan; replan_failed: no plan from the observed state was found, so "
        "the job keeps its last good plan, which no longer fits the world (stop, or report again)"))
    attempt: int | None = Field(description="the replan attempt's seq, when there was one")
    failure_reason: FailureReason | None = Field(
        description="why the replan failed (replan_failed only)")
    failure_message: str | None = Field(description="the replan's failure in words")


class HeldPlanOut(BaseModel):
    """One plan a job held while its plan was improved."""

    revision: int = Field(description="its plan_revision")
    cost: float
    config: str | None = Field(description="the search that found it")
    at: str = Field(description="since when the job held it: the first plan since the job "
                    "succeeded, each cheaper one since it replaced the one before")


class ImprovementOut(BaseModel):
    """A succeeded job's background search for a cheaper plan."""

    state: Literal["running", "finished", "optimal", "cancelled", "stopped", "interrupted"] = \
        Field(description="running; finished: the budget is spent; optimal: the plan is proven "
              "optimal; cancelled: DELETE stopped it; stopped: another plan (an execution "
              "replan, an accepted proposal) replaced the one searched; interrupted: the "
              "process searching stopped")
    quality: PlanQuality
    budget_s: float
    steps: int = Field(description="searches run (each an attempt of kind plan_improvement), "
                       "counted when the search ends")
    started_at: str | None
    finished_at: str | None
    reason: str | None = Field(description="why it ended, in words")
    resumes: int = Field(default=0, description=(
        "times another process took the search over after the one searching died or stopped "
        "(it goes on with the budget left)"))
    plans: list[HeldPlanOut] = Field(default_factory=list, description=(
        "the plans the job held, oldest first: the one the search started from, then each "
        "cheaper one it put in place (a proposed plan is not held); empty before the search "
        "began"))


class ProposedPlanOut(BaseModel):
    """A cheaper plan offered beside the job's plan (progress was reported on that one). It is
    a whole plan of the job's problem, from its initial state: accepting it restarts execution
    at its step 1."""

    plan: list[str]
    plan_words: list[str]
    cost: float
    config: str = Field(description="the search that found it")
    lower_bound: float | None
    optimal: bool
    revision: int = Field(description="the plan_revision it would replace: accept with it")


class ProposalAccept(Strict):
    """Accept the job's proposed plan in place of its plan."""

    revision: int = Field(ge=1, le=1_000_000_000, description=(
        "the job's plan_revision the proposal was offered for (409 if the plan changed since)"))


class JobOut(BaseModel):
    """A planning job: its state and, once it succeeded, its plan."""

    id: str
    status: JobStatus
    system: System | None = Field(description="which system holds or finished the job")
    domain: str
    domain_version: int | None = Field(description=(
        "the version of the registered domain the job was planned with; its slow rounds, "
        "replans and plan exports use that version, not a newer one; null for a built-in "
        "domain and for jobs from before domains had versions"))
    task: str
    failure_reason: FailureReason | None = Field(description=(
        "why the job failed, e.g. extraction_error (no JSON answer), llm_timeout (no answer in "
        "time), invalid_extraction, unsolvable, slow_llm_error, rounds_exhausted"))
    failure_message: str | None = Field(description=(
        "the failure in words: for llm_timeout the wait and the setting to raise; after slow "
        "rounds, each round's reason and cause"))
    repair_skipped: str | None = Field(description="why no repair ran after a failed attempt")
    plan: list[str] | None
    plan_words: list[str] | None = Field(description="the plan in the domain's words")
    # A float in the database, an int where the planner's answer is shown before it is stored:
    # each is shown as it is.
    cost: float | int | None
    lower_bound: float | None = Field(description=(
        "no plan of the job's problem costs less: the cost itself once optimal, else the "
        "bound an optimal search reached; null when none ran far enough"))
    optimal: bool = Field(description="true only once a search proved the plan's cost minimal")
    plan_revision: int | None = Field(description=(
        "1 for the first plan, one more each time another plan replaced it (an improvement, "
        "an execution replan, an accepted proposal); null without a plan"))
    improvement: ImprovementOut | None = Field(description=(
        "the background search for a cheaper plan; null when none ran (quality first, or "
        "the job did not succeed)"))
    proposed_plan: ProposedPlanOut | None = Field(description=(
        "a cheaper plan of the job's problem found after progress was reported on its plan: "
        "offered, not put in place (POST /v1/jobs/{id}/proposal accepts it)"))
    planner_config: str | None
    corroborated: bool | None = Field(description=(
        "the plan also holds on a second, complete reading of the task text (the offline "
        "reader); false: that reading was incomplete, so only the model's reading stands; "
        "null: no second reading ran (the offline reader or the ground truth read the task)"))
    rounds_used: int
    attempts: int | None = Field(description="how many attempts the job has (not in listings)")
    cancel_requested: bool
    progress: ProgressRecordOut | None = Field(
        description="the last execution report (POST /v1/jobs/{id}/progress), null before any")
    version: int = Field(description="grows with every change; the ETag is made of it")
    created_at: str | None = Field(description="ISO 8601, like every time here")
    updated_at: str | None
    started_at: str | None
    finished_at: str | None
    links: JobLinks


class ProgressRequest(Strict):
    """A robot's report on one step of a succeeded job's current plan."""

    step: int = Field(ge=1, le=1_000_000, description="1-based, in the job's current plan")
    status: Literal["done", "failed"]
    observation: str | dict[str, Any] | None = Field(
        default=None, description="the whole observed state now: extraction-format facts "
        "({\"objects\": [...], \"init\": [...]}, the job's objects need not be repeated) or a "
        "scene graph; text is refused. None: the state the plan expects")

    _shallow = field_validator("observation")(shallow_observation)


class ProgressOut(BaseModel):
    """What a progress report did: recorded it, and replanned when the world differed."""

    job: JobOut
    replanned: bool = Field(description=(
        "a replan attempt ran: it replaced the job's plan, or failed and left the plan "
        "(job.progress.outcome says which)"))
    repeated: bool = Field(description="the same report as the last one: nothing changed")
    attempt: int | None = Field(description="the replan attempt's seq")
    missing: list[str] = Field(description="facts expected after the step but not observed")
    unexpected: list[str] = Field(description="facts observed but not expected")


class FastOut(BaseModel):
    """How the fast system's attempt inside the request went."""

    succeeded: bool
    failure_reason: FailureReason | None
    failure_message: str | None
    timings: dict[str, float]
    diagnostics: list[DiagnosticOut]


class PlanOut(JobOut):
    """``POST /v1/plans``: the job, with the fast attempt of this request (``extractor``,
    ``fast``), or, answering an earlier request with the same Idempotency-Key, with
    ``idempotent_replay`` instead."""

    extractor: Extractor | None = None
    fast: FastOut | None = None
    idempotent_replay: bool | None = None


class JobPage(BaseModel):
    items: list[JobOut]
    next_cursor: str | None = Field(description="pass as ``cursor`` for the next page")


class RevisionOut(BaseModel):
    """A PDDL problem a round of the job planned with."""

    id: str
    seq: int
    parent_id: str | None
    source: str
    round: int
    pddl: str
    sha256: str


class LlmCallOut(BaseModel):
    id: str
    purpose: str
    model: str
    base_url: str
    messages: Any
    response_format: str | None
    raw_response: str | None
    parsed: Any
    parse_error: str | None
    prompt_tokens: int | None
    completion_tokens: int | None
    latency_s: float | int | None
    retries: int
    status_code: int | None
    error: str | None


class AttemptOut(BaseModel):
    """One attempt at the job: what was extracted, checked, planned and validated."""

    id: str
    seq: int
    system: System
    round: int
    kind: RoundKind
    extractor: Extractor | None
    model: str | None
    outcome: AttemptOutcome
    failure_reason: FailureReason | None
    failure_message: str | None
    plan_words: list[str] | None
    extraction: Any
    checked_extraction: Any
    planner_outcome: str | None
    planner_output: dict[str, Any] | None
    plan: list[str] | None
    validation: dict[str, Any] | None
    timings: dict[str, Any]
    corroboration: dict[str, Any] | None = Field(default=None, description=(
        "a model's extraction beside the offline reader's: whether that reading was complete, "
        "the facts only in one of them (objects, init, goal, numbers), and whether the plan "
        "holds on it"))
    started_at: str | None = Field(description="when the attempt began, before its extraction")
    finished_at: str | None = Field(description="when the attempt ended")
    revision: RevisionOut | None
    llm_calls: list[LlmCallOut]
    diagnostics: list[DiagnosticOut]


class AttemptList(BaseModel):
    job_id: str
    items: list[AttemptOut]


class Health(BaseModel):
    status: str
    version: str


class Readiness(BaseModel):
    status: str = Field(description="ready or not_ready (then the status code is 503)")
    checks: dict[str, str]


class Problem(BaseModel):
    """RFC 9457 problem details, the body of every error; some codes add members (``errors``
    of a validation error, ``scope`` and ``limit`` of a refused event stream)."""

    model_config = ConfigDict(extra="allow")

    type: str
    title: str
    status: int
    detail: str
    code: str = Field(description="stable: what a client branches on")
    instance: str | None = Field(default=None, description="the request's path")


class SolveResponse(BaseModel):
    status: str
    plan: list[str]
    plan_words: list[str] | None = None
    cost: int | None = Field(description="sum of the action costs (the length, for unit cost)")
    lower_bound: int | None = Field(
        description="no plan costs less: the cost itself when optimal, else the f-bound the "
        "optimal search reached; null when none ran far enough")
    optimal: bool = Field(description="true only when the cost is proven minimal")
    quality: Quality
    config: str = Field(description="the search that found the plan (the last that ran, if none)")
    planner_time_s: float
    message: str
    diagnostics: list[DiagnosticOut]
    structured_plan: dict[str, Any] | None = Field(
        default=None, description="only when the request asked (``structured``): the plan step "
        "by step (the StructuredPlan schema of ``GET /v1/jobs/{id}/plan``), null unless solved")


class ValidateRequest(Strict):
    domain: str | None = Field(default=None, max_length=64)
    domain_pddl: str | None = Field(default=None, max_length=MAX_PDDL)
    problem_pddl: str = Field(min_length=1, max_length=MAX_PDDL)
    plan: list[str] | str = Field(description="steps like '(pick-up b1)' or sas_plan text")


class ValidateResponse(BaseModel):
    valid: bool
    failed_step: int | None
    reason: str
    unsatisfied: list[str]
    unmet_goals: list[str]
    cost: int | None
    steps: int
    plan_form: str = "plain"
    """How the plan was written: ``plain`` lines, ``timestamped`` ones (``0.000: (a b) [1.000]``)
    or a JSON ``list``."""
    explanation: str | None = None
    diagnostics: list[DiagnosticOut] = []


class DomainSummary(BaseModel):
    id: str
    title: str
    description: str
    planner_config: str
    builtin: bool


class DomainList(BaseModel):
    items: list[DomainSummary]


class DomainDetail(DomainSummary):
    types: dict[str, Any]
    predicates: dict[str, Any]
    functions: dict[str, Any] = Field(default_factory=dict, description=(
        "the numeric functions a task states values of (action costs: \"the road from {0} to "
        "{1} is {2} long\"), with their argument types and templates; empty for most domains"))
    actions: dict[str, Any]
    constants: dict[str, str]
    extraction_schema: dict[str, Any]
    example: dict[str, Any] | None = Field(
        description="the worked example (task, extraction); null for a domain without one")
    pddl: str
    yaml: str = Field(description="the domain.yaml the domain was loaded from (drafted or sent; "
                      "drafted entries say drafted: true); served alone on Accept: "
                      "application/yaml")
    version: int | None = Field(
        default=None, description="a registered domain's version: 1 at registration, one "
        "more at each PUT that changes it (also its ETag, for If-Match); null for a built-in")


class DomainCreate(Strict):
    pddl: str = Field(min_length=1, max_length=MAX_PDDL)
    yaml: str | None = Field(
        default=None, min_length=1, max_length=500_000,
        description="domain.yaml: id, title, glossary, planner, example; left out, the service "
        "drafts one from the PDDL (every drafted entry says drafted: true)")
    id: str | None = Field(
        default=None, min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_-]*$",
        description="the domain's id; by default the yaml's id, or the PDDL's (domain NAME)")
    example_problem: str | None = Field(
        default=None, min_length=1, max_length=MAX_PDDL,
        description="a problem PDDL to draft the worked example from (only without yaml); "
        "left out, a drafted domain has no worked example and its prompts are zero-shot")
    public: bool = Field(default=False, description="visible to every tenant")


class DomainUpdate(Strict):
    """``PUT /v1/domains/{id}``: a new version of a registered domain, with the texts sent and
    the current version's texts for the one left out."""

    pddl: str | None = Field(
        default=None, min_length=1, max_length=MAX_PDDL,
        description="the new domain PDDL; left out, the current version's")
    yaml: str | None = Field(
        default=None, min_length=1, max_length=500_000,
        description="the new domain.yaml (its id stays the domain's); left out, the current "
        "version's, which must then fit the new PDDL")

    @model_validator(mode="after")
    def _something(self) -> DomainUpdate:
        if self.pddl is None and self.yaml is None:
            raise ValueError("send 'pddl', 'yaml' or both: the new version's texts")
        return self


def _inlined(schema: Any, defs: dict[str, Any]) -> Any:
    if isinstance(schema, dict):
        ref = schema.get("$ref")
        if isinstance(ref, str) and ref.startswith("#/$defs/"):
            return _inlined(defs[ref.removeprefix("#/$defs/")], defs)
        return {k: _inlined(v, defs) for k, v in schema.items() if k not in ("$defs", "$schema")}
    if isinstance(schema, list):
        return [_inlined(v, defs) for v in schema]
    return schema


STRUCTURED_PLAN_SCHEMA: dict[str, Any] = _inlined(PLAN_JSON_SCHEMA, PLAN_JSON_SCHEMA["$defs"])
"""``PLAN_JSON_SCHEMA`` with its ``$defs`` written in place: its ``#/$defs/`` references would
point into the OpenAPI document, not the schema, once inside it."""
