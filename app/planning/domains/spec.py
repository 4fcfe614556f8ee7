"""A domain as the service knows it: PDDL model, glossary, planner config, worked example.

``load_domain`` reads the two texts (``domain.pddl`` and ``domain.yaml``) and checks they agree;
``load_domain_dir`` reads one folder of ``domains/``. Deeper checks that need the planner (the
example solves) live in ``app.planning.domains.library``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from app.planning.domains.glossary import Glossary, GlossaryError, parse_glossary, template_slots
from app.planning.domains.yaml_text import load_yaml
from app.planning.downward.configs import CONFIGS, DEFAULT_PORTFOLIO, PORTFOLIOS
from app.planning.model.errors import ExtractionFormatError, PDDLParseError
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import DomainModel, parse_domain
from app.planning.observe.scene_graph import SceneGraphError, parse_spec, spec_predicates

DOMAIN_ID = re.compile(r"^[a-z][a-z0-9_-]{0,63}$")
DEFAULT_CONFIG = "lama-first"
MAX_YAML_CHARS = 500_000


class DomainSpecError(GlossaryError):
    """A domain's texts are malformed or disagree with each other."""

    code = "invalid_domain"


@dataclass(frozen=True)
class DomainSpec:
    id: str
    title: str
    description: str
    planner_config: str
    model: DomainModel
    glossary: Glossary
    example_task: str
    example_extraction: Extraction
    scene_graph: Mapping[str, Any] | None = None
    aliases: tuple[str, ...] = ()
    """Other names the domain is known by (a benchmark suite's folder or PDDL name)."""
    replan_portfolio: str | None = DEFAULT_PORTFOLIO
    """The portfolio the slow system re-plans a timed-out problem with (``planner.portfolio``);
    None: its own config again (the default for a domain whose config is not lama-first)."""
    pddl_text: str = field(default="", repr=False)
    yaml_text: str = field(default="", repr=False)


def _require_str(data: Mapping[str, Any], key: str) -> str:
    value = data.get(key)
    if not isinstance(value, str) or not value.strip():
        raise DomainSpecError(f"domain.yaml: '{key}' must be a non-empty string")
    return value.strip()


def _check_templates(name: str, arity: int, templates: tuple[str, ...], where: str) -> None:
    for template in templates:
        slots = template_slots(template)
        if sorted(slots) != list(range(arity)):
            raise DomainSpecError(
                f"domain.yaml: {where} '{name}' template {template!r} must name each of its "
                f"{arity} argument(s) {{0}}..{{{arity - 1}}} exactly once"
            )


def _check_glossary(model: DomainModel, glossary: Glossary) -> None:
    declared_types = set(model.types) - {"object"}
    _same_names("types", declared_types, set(glossary.types))
    _same_names("constants", set(model.constants), set(glossary.constants))
    _same_names("predicates", set(model.predicates), set(glossary.predicates))
    _same_names("actions", set(model.actions), set(glossary.actions))
    for name, gloss in glossary.predicates.items():
        arity = model.predicates[name].arity
        if not gloss.templates:
            raise DomainSpecError(f"domain.yaml: predicate '{name}' needs at least one template")
        _check_templates(name, arity, gloss.templates, "predicate")
        _check_templates(name, arity, gloss.negated_templates, "predicate")
        _check_templates(name, arity, gloss.count_templates, "predicate")
    for name, action in glossary.actions.items():
        _check_templates(name, model.actions[name].arity, (action.template,), "action")
    for default in glossary.defaults:
        unknown = sorted(set(default.unless) - set(model.predicates))
        if unknown:
            raise DomainSpecError(f"domain.yaml: default {default.states!r} names predicates the "
                                  f"PDDL does not declare: {', '.join(unknown)}")


def _same_names(section: str, in_pddl: set[str], in_yaml: set[str]) -> None:
    missing = sorted(in_pddl - in_yaml)
    extra = sorted(in_yaml - in_pddl)
    if missing:
        raise DomainSpecError(f"domain.yaml: {section} not glossed: {', '.join(missing)}")
    if extra:
        raise DomainSpecError(
            f"domain.yaml: {section} glossed but not in the PDDL: {', '.join(extra)}"
        )


def _check_scene_graph(model: DomainModel, section: Any) -> None:
    if not isinstance(section, Mapping):
        raise DomainSpecError("domain.yaml: 'scene_graph' must be a mapping")
    try:
        arities = spec_predicates(parse_spec(section))
    except SceneGraphError as exc:
        raise DomainSpecError(f"domain.yaml: scene_graph: {exc}") from exc
    for name, arity in sorted(arities.items()):
        sig = model.predicates.get(name)
        if sig is None or sig.arity != arity:
            raise DomainSpecError(
                f"domain.yaml: scene_graph uses predicate '{name}' with {arity} argument(s), "
                "which the PDDL does not declare so"
            )


def load_domain(pddl_text: str, yaml_text: str, *, expected_id: str | None = None) -> DomainSpec:
    """Read a domain from its two texts. Raises ``DomainSpecError`` or ``PDDLParseError``."""
    if len(yaml_text) > MAX_YAML_CHARS:
        raise DomainSpecError(f"domain.yaml is larger than {MAX_YAML_CHARS} characters")
    try:
        data = load_yaml(yaml_text)
    except yaml.YAMLError as exc:
        raise DomainSpecError(f"domain.yaml is not valid YAML: {exc}") from exc
    if not isinstance(data, Mapping):
        raise DomainSpecError("domain.yaml must be a mapping")
    domain_id = _require_str(data, "id")
    if not DOMAIN_ID.match(domain_id):
        raise DomainSpecError(
            f"domain id {domain_id!r} must match {DOMAIN_ID.pattern} (lower case, digits, - or _)"
        )
    if expected_id is not None and domain_id != expected_id:
        raise DomainSpecError(f"domain.yaml id '{domain_id}' differs from its folder '{expected_id}'")
    try:
        model = parse_domain(pddl_text)
    except PDDLParseError as exc:
        raise PDDLParseError(f"domain '{domain_id}': {exc}") from exc
    if model.name != domain_id:
        raise DomainSpecError(
            f"the PDDL domain is named '{model.name}' but domain.yaml says id '{domain_id}'"
        )
    glossary = parse_glossary(data)
    _check_glossary(model, glossary)
    planner = data.get("planner") or {}
    if not isinstance(planner, Mapping):
        raise DomainSpecError("domain.yaml: 'planner' must be a mapping")
    config = planner.get("config", DEFAULT_CONFIG)
    if not isinstance(config, str) or config not in CONFIGS:
        raise DomainSpecError(
            f"domain.yaml: planner.config {config!r} is not one of {', '.join(CONFIGS)}"
        )
    # A domain that chose another config (an optimal one, say) keeps it unless it names a portfolio.
    portfolio = planner.get("portfolio", DEFAULT_PORTFOLIO if config == DEFAULT_CONFIG else None)
    if portfolio is not None and (not isinstance(portfolio, str) or portfolio not in PORTFOLIOS):
        raise DomainSpecError(
            f"domain.yaml: planner.portfolio {portfolio!r} is not one of {', '.join(PORTFOLIOS)}"
        )
    example = data.get("example")
    if not isinstance(example, Mapping):
        raise DomainSpecError("domain.yaml: 'example' with 'task' and 'extraction' is required")
    try:
        example_extraction = Extraction.from_json(example.get("extraction"))
    except ExtractionFormatError as exc:
        raise DomainSpecError(f"domain.yaml: example.extraction: {exc}") from exc
    scene_graph = data.get("scene_graph")
    if scene_graph is not None:
        _check_scene_graph(model, scene_graph)
    aliases = data.get("aliases") or []
    if not isinstance(aliases, list) or not all(isinstance(a, str) for a in aliases):
        raise DomainSpecError("domain.yaml: 'aliases' must be a list of names")
    return DomainSpec(
        id=domain_id,
        title=_require_str(data, "title"),
        description=_require_str(data, "description"),
        planner_config=config,
        model=model,
        glossary=glossary,
        example_task=_require_str(example, "task"),
        example_extraction=example_extraction,
        scene_graph=scene_graph,
        aliases=tuple(aliases),
        replan_portfolio=portfolio,
        pddl_text=pddl_text,
        yaml_text=yaml_text,
    )


def load_domain_dir(folder: Path) -> DomainSpec:
    """Read ``folder/domain.pddl`` and ``folder/domain.yaml``; the folder name is the id."""
    try:
        pddl_text = (folder / "domain.pddl").read_text(encoding="utf-8")
        yaml_text = (folder / "domain.yaml").read_text(encoding="utf-8")
    except OSError as exc:
        raise DomainSpecError(f"cannot read domain folder {folder}: {exc}") from exc
    return load_domain(pddl_text, yaml_text, expected_id=folder.name)
